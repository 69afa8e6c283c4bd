# Textures and height fields (OpenImageIO's TextureSystem and relief's own MIP sampler), and
# normal maps made from a height image.
relief_layer(textures
  SOURCES height_fields.cpp mip_sampler.cpp normalmap_from_height.cpp textures.cpp
  LAYERS image core
  LIBRARIES OpenImageIO::OpenImageIO)

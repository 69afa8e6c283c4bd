# Images (float pixels with named channels), their files through OpenImageIO, and filling
# uncovered texels.
relief_layer(image
  SOURCES dilate.cpp image.cpp image_io.cpp
  LAYERS core
  LIBRARIES OpenImageIO::OpenImageIO)

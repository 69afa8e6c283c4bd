# True displacement: meshes diced against the camera until edges are short on screen, then
# moved along their normals by the height.
relief_layer(displacement
  SOURCES dicing.cpp parallax_predictor.cpp
  LAYERS scene core)

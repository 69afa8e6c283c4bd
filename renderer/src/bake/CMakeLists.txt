# Baking a high-resolution mesh onto a low one's UVs: normal, height and occlusion maps.
relief_layer(bake
  SOURCES baker.cpp
  LAYERS render accel geometry scene image core)

# Baking a high-resolution mesh onto a low one's UVs: normal, height and occlusion maps, and
# the bake job (`relief bake`).
relief_layer(bake
  SOURCES bake_job.cpp baker.cpp
  LAYERS render accel geometry scene textures image core)

# Embree: the BVH over the traced geometry, closest-hit and occlusion queries, ray recording.
relief_layer(accel
  SOURCES embree_accel.cpp
  LAYERS geometry core
  LIBRARIES embree)

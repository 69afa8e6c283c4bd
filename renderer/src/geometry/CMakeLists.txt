# The geometry as traced: world-space and instanced meshes, diced meshes, sphere lights, and
# the shading point of a hit.
relief_layer(geometry
  SOURCES scene_geometry.cpp
  LAYERS displacement scene core)

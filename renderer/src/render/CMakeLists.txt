# Rendering: camera, film, lights, the whitted and path integrators, the tiled renderer, and
# partial images of a shard.
relief_layer(render
  SOURCES film.cpp integrator.cpp lights.cpp partial_image.cpp path.cpp renderer.cpp whitted.cpp
  LAYERS accel geometry scene textures image core)

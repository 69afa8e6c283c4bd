# Rendering: camera, film, lights, the whitted and path integrators, the tiled renderer, the
# metadata of render parts, and the render job (`relief render`).
relief_layer(render
  SOURCES film.cpp integrator.cpp lights.cpp part_metadata.cpp path.cpp render_job.cpp
          render_stats.cpp renderer.cpp whitted.cpp
  LAYERS accel geometry scene textures image core)

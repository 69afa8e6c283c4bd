# Errors and exit statuses, JSON checks, files written atomically, the stop flag, output
# locks, clocks, progress, the sampler, rays and the film projection: what every layer uses.
relief_layer(core
  SOURCES atomic_file.cpp clock.cpp error.cpp format.cpp hash.cpp html.cpp install_layout.cpp json_checks.cpp output_lock.cpp process_memory.cpp progress.cpp
          sampler.cpp stop.cpp
  LIBRARIES relief_plugin_api nlohmann_json::nlohmann_json TBB::tbb Threads::Threads)
target_compile_definitions(relief_core PUBLIC RELIEF_VERSION="${PROJECT_VERSION}")

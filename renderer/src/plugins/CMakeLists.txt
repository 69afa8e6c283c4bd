# Finding, loading and checking material plugins (materials/*.so) and handing them parameters.
relief_layer(plugins
  SOURCES json_params.cpp plugin_doc.cpp registry.cpp
  LAYERS core
  LIBRARIES ${CMAKE_DL_LIBS})
target_compile_definitions(relief_plugins PRIVATE
  RELIEF_BUILD_PLUGIN_DIR="${RELIEF_PLUGIN_OUTPUT_DIR}"
  RELIEF_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/lib/relief/materials")

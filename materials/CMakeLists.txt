# One plugin per file: materials/<name>.cpp becomes the loadable module <name>.so in
# build/materials/, where build/relief looks first.
file(GLOB RELIEF_PLUGIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(RELIEF_PLUGINS "" CACHE INTERNAL "names of the material plugins")
foreach(src ${RELIEF_PLUGIN_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_library(plugin_${name} MODULE ${src})
  set_target_properties(plugin_${name} PROPERTIES OUTPUT_NAME ${name} PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${RELIEF_PLUGIN_OUTPUT_DIR} CXX_VISIBILITY_PRESET hidden)
  target_link_libraries(plugin_${name} PRIVATE relief_plugin_api)
  target_link_libraries(plugin_${name} PRIVATE relief_warnings)
  install(TARGETS plugin_${name} LIBRARY DESTINATION lib/relief/materials)
  list(APPEND RELIEF_PLUGINS plugin_${name})
endforeach()
set(RELIEF_PLUGINS ${RELIEF_PLUGINS} CACHE INTERNAL "names of the material plugins")
if(RELIEF_PLUGINS)
  add_dependencies(relief ${RELIEF_PLUGINS})
endif()

# One plugin per file: materials/<name>.cpp becomes the loadable module <name>.so in
# build/materials/, where build/relief looks first. The file name is the plugin's name
# (RELIEF_PLUGIN_NAME), the "type" scenes write.
#
# materials/shared/ holds the helpers only these plugins use (the fixes for perturbed
# normals, microfacet normal mapping, per-object warnings): included as "shared/...", by the
# plugins and by the tests that check the helpers alone (relief_material_helpers).
add_library(relief_material_helpers INTERFACE)
target_include_directories(relief_material_helpers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relief_material_helpers INTERFACE relief_plugin_api)

set(RELIEF_PLUGINS "" CACHE INTERNAL "names of the material plugins")
# The plugins, by name: NAME.cpp builds NAME.so, and NAME is what scenes write.
set(RELIEF_PLUGIN_NAMES bump conductor dielectric diffuse emissive gltf_pbr normalmap parallax
    plastic pom)
foreach(name ${RELIEF_PLUGIN_NAMES})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  add_library(plugin_${name} MODULE ${src})
  set_target_properties(plugin_${name} PROPERTIES OUTPUT_NAME ${name} PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${RELIEF_PLUGIN_OUTPUT_DIR} CXX_VISIBILITY_PRESET hidden)
  target_link_libraries(plugin_${name} PRIVATE relief_material_helpers relief_warnings)
  target_compile_definitions(plugin_${name} PRIVATE RELIEF_PLUGIN_NAME="${name}")
  install(TARGETS plugin_${name} LIBRARY DESTINATION lib/relief/materials)
  list(APPEND RELIEF_PLUGINS plugin_${name})
endforeach()
set(RELIEF_PLUGINS ${RELIEF_PLUGINS} CACHE INTERNAL "names of the material plugins")
if(RELIEF_PLUGINS)
  add_dependencies(relief ${RELIEF_PLUGINS})
endif()

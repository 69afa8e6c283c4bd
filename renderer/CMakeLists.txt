# The library is one static library per folder of src/, built bottom-up. Each folder's
# CMakeLists.txt lists its sources and the layers below it that it uses (relief_layer below);
# nothing else is linked, so a call that points up a layer fails to link, and
# scripts/check_layers.py (the `layers` test) checks the #includes against the same lists.
# docs/architecture.md draws the graph. The command line (src/cli) is the executable on top.
set(RELIEF_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/src)

# The plugin interface is header-only and carries no dependency beyond GLM.
add_library(relief_plugin_api INTERFACE)
target_include_directories(relief_plugin_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(relief_plugin_api INTERFACE glm::glm)

# Warnings for everything relief compiles (plugins and tests included); RELIEF_WERROR=ON (CI)
# makes them errors.
option(RELIEF_WERROR "treat compiler warnings as errors" OFF)
add_library(relief_warnings INTERFACE)
target_compile_options(relief_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter
  $<$<BOOL:${RELIEF_WERROR}>:-Werror>)

# relief_layer(NAME SOURCES a.cpp ... LAYERS lower layers ... LIBRARIES third-party targets ...)
function(relief_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;LAYERS;LIBRARIES" ${ARGN})
  set(layers "")
  foreach(layer ${L_LAYERS})
    list(APPEND layers relief_${layer})
  endforeach()
  add_library(relief_${name} STATIC ${L_SOURCES})
  target_include_directories(relief_${name} PUBLIC ${RELIEF_SOURCE_ROOT})
  target_link_libraries(relief_${name} PUBLIC ${layers} ${L_LIBRARIES} PRIVATE relief_warnings)
  set_property(GLOBAL APPEND PROPERTY RELIEF_LAYERS relief_${name})
endfunction()

# Bottom to top: a folder may use only folders listed before it.
foreach(layer core image plugins textures scene displacement geometry accel render bake compare
              shard bench study regress)
  add_subdirectory(src/${layer})
endforeach()

# Every layer, for the tests and the command line.
get_property(_layers GLOBAL PROPERTY RELIEF_LAYERS)
add_library(relief_library INTERFACE)
target_link_libraries(relief_library INTERFACE ${_layers})

add_subdirectory(src/cli)

# The command line: each command parses its options and calls the library.
add_executable(relief
  main.cpp cmd_bake.cpp cmd_bench.cpp cmd_compare.cpp cmd_merge.cpp cmd_normalmap.cpp
  cmd_plugins.cpp cmd_regress.cpp cmd_render.cpp cmd_study.cpp scene_options.cpp)
target_link_libraries(relief PRIVATE relief_library CLI11::CLI11 relief_warnings)
install(TARGETS relief RUNTIME DESTINATION bin)

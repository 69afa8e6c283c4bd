# libFuzzer targets, one per loader relief reads untrusted files with (built with clang when
# RELIEF_FUZZ=ON, normally by scripts/sanitize.sh together with ASan and UBSan):
#   fuzz_scene  a JSON scene        fuzz_gltf   a .gltf / .glb
#   fuzz_study  a study file        fuzz_suite  a regression suite file
#   fuzz_merge  the part headers relief merge reads (text form: see fuzz_merge.cpp)
# Each is a CTest test (label fuzz) that runs for RELIEF_FUZZ_SECONDS from the seeds below (the
# shipped scenes, studies, suites and glTF files) and fails on any crash, sanitizer report,
# hang, or exception other than InputError; the input that did it lands in
# build/fuzz/artifacts/. Run one longer by hand:
#   build/tests/fuzz/fuzz_scene -max_total_time=600 build/fuzz/corpus/scene build/fuzz/seeds/scene
set(RELIEF_FUZZ_SECONDS 30 CACHE STRING "seconds each fuzz test runs")
set(fuzz_root ${CMAKE_BINARY_DIR}/fuzz)

# The folders the targets write their inputs into mirror scenes/ and tests/regression/ with
# the files linked, so an input's relative names resolve as beside the shipped files.
function(relief_fuzz_mirror source target)
  file(MAKE_DIRECTORY ${target})
  file(GLOB entries LIST_DIRECTORIES true ${source}/*)
  foreach(entry ${entries})
    get_filename_component(name ${entry} NAME)
    if(NOT EXISTS ${target}/${name})
      file(CREATE_LINK ${entry} ${target}/${name} SYMBOLIC)
    endif()
  endforeach()
endfunction()
file(MAKE_DIRECTORY ${fuzz_root}/work/scenes)
relief_fuzz_mirror(${PROJECT_SOURCE_DIR}/scenes/studies ${fuzz_root}/work/scenes/studies)
relief_fuzz_mirror(${PROJECT_SOURCE_DIR}/scenes ${fuzz_root}/work/scenes)
relief_fuzz_mirror(${PROJECT_SOURCE_DIR}/tests/regression ${fuzz_root}/work/tests/regression)

# Seeds, copied into one folder per target (libFuzzer reads folders, not lists of files).
file(GLOB seeds_scene ${PROJECT_SOURCE_DIR}/scenes/*.json ${PROJECT_SOURCE_DIR}/scenes/*/*.json
     ${PROJECT_SOURCE_DIR}/tests/regression/scenes/*.json)
list(FILTER seeds_scene EXCLUDE REGEX "/studies/")
file(GLOB seeds_gltf ${PROJECT_SOURCE_DIR}/scenes/*/*.gltf ${PROJECT_SOURCE_DIR}/scenes/*/*/*.gltf
     ${CMAKE_CURRENT_SOURCE_DIR}/seeds/gltf/*)
file(GLOB seeds_study ${PROJECT_SOURCE_DIR}/scenes/studies/*.json)
file(GLOB seeds_suite ${PROJECT_SOURCE_DIR}/tests/regression/*.json)
file(GLOB seeds_merge ${CMAKE_CURRENT_SOURCE_DIR}/seeds/merge/*)
# Big seeds (a baking model's 750 kB of data URIs) make a target do one run a second.
foreach(target scene gltf study suite)
  foreach(seed ${seeds_${target}})
    file(SIZE ${seed} bytes)
    if(bytes GREATER 65536)
      list(REMOVE_ITEM seeds_${target} ${seed})
    endif()
  endforeach()
endforeach()

foreach(target scene gltf study suite merge)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE relief_library)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${target} PRIVATE RELIEF_FUZZ_WORK_DEFAULT="${fuzz_root}/work")
  add_dependencies(fuzz_${target} ${RELIEF_PLUGINS})
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

  file(REMOVE_RECURSE ${fuzz_root}/seeds/${target})
  file(MAKE_DIRECTORY ${fuzz_root}/seeds/${target} ${fuzz_root}/corpus/${target}
       ${fuzz_root}/artifacts)
  file(COPY ${seeds_${target}} DESTINATION ${fuzz_root}/seeds/${target})
  add_test(NAME fuzz.${target}
    COMMAND fuzz_${target} -max_total_time=${RELIEF_FUZZ_SECONDS} -timeout=30 -rss_limit_mb=3072
            -print_final_stats=1 -artifact_prefix=${fuzz_root}/artifacts/${target}-
            ${fuzz_root}/corpus/${target} ${fuzz_root}/seeds/${target}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz
    TIMEOUT 600
    ENVIRONMENT "RELIEF_FUZZ_WORK=${fuzz_root}/work;TMPDIR=${fuzz_root}/tmp;XDG_CACHE_HOME=${fuzz_root}/cache")
endforeach()
file(MAKE_DIRECTORY ${fuzz_root}/tmp ${fuzz_root}/cache)

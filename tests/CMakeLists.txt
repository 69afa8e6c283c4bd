# tests/ mirrors the source tree: tests/<folder>/*_test.cpp (for renderer/src/<folder>/ and
# materials/) build into one GoogleTest binary per folder (test_render, test_materials, ...),
# each test registered with CTest and labelled with its folder. Beside them: support/ (shared
# helpers), stress/ and slurm/ (end-to-end runs of the stress scenes and of a Slurm cluster),
# regression/ (the regression suites), scripts/ (Python), fuzz/ and benchmarks/.
include(GoogleTest)
set(RELIEF_SLURM_STATE ${CMAKE_BINARY_DIR}/slurm-cluster)

file(GLOB RELIEF_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(relief_test_support STATIC ${RELIEF_TEST_SUPPORT})
target_link_libraries(relief_test_support PUBLIC relief_library relief_material_helpers GTest::gtest)
target_include_directories(relief_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(relief_test_support PUBLIC
  RELIEF_TEST_PLUGIN_DIR="${RELIEF_PLUGIN_OUTPUT_DIR}"
  RELIEF_BINARY="$<TARGET_FILE:relief>"
  RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB RELIEF_TEST_AREAS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${RELIEF_TEST_AREAS})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(area ${dir} NAME)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(test_${area} ${sources})
  target_link_libraries(test_${area} PRIVATE relief_test_support GTest::gtest_main)
  add_dependencies(test_${area} relief ${RELIEF_PLUGINS})
  if(area STREQUAL "slurm")
    # Against the one-node cluster the fixture below starts; one at a time (shared job queue).
    gtest_discover_tests(test_${area} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${area} TIMEOUT 900
        FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm_cluster
        ENVIRONMENT SLURM_CONF=${RELIEF_SLURM_STATE}/slurm.conf)
  else()
    gtest_discover_tests(test_${area} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES LABELS ${area} DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# A private one-node Slurm cluster (munge, slurmctld, slurmd on loopback ports, state in the
# build tree) for the tests labelled slurm; stopped again after them, whatever they did.
add_test(NAME slurm_cluster_start
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-local.sh start ${RELIEF_SLURM_STATE})
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP slurm_cluster LABELS slurm
  TIMEOUT 120)
add_test(NAME slurm_cluster_stop
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-local.sh stop ${RELIEF_SLURM_STATE})
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP slurm_cluster LABELS slurm
  TIMEOUT 120)

# The study chart script's unit tests (Debian's interpreter: it has python3-matplotlib).
add_test(NAME study_charts
  COMMAND /usr/bin/python3 -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/scripts -v)
set_tests_properties(study_charts PROPERTIES LABELS study TIMEOUT 120
  ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# The library's layers: no #include or declared link points up (scripts/check_layers.py).
add_test(NAME layers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
  ${PROJECT_SOURCE_DIR})
set_tests_properties(layers PROPERTIES LABELS architecture TIMEOUT 60)

# Micro-benchmarks (tests/benchmarks/, built only when Google Benchmark is found).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()
add_subdirectory(regression)
if(RELIEF_FUZZ)
  add_subdirectory(fuzz)
endif()

cmake_minimum_required(VERSION 3.20)
project(relief VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Everything a user runs lands at the top of the build tree: build/relief and
# build/materials/*.so, so the binary finds its plugins with no environment set.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(RELIEF_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/materials)

# Checked builds (scripts/sanitize.sh): RELIEF_SANITIZE=address,undefined instruments every
# target, plugins and tests included, and makes undefined behaviour abort; RELIEF_FUZZ=ON
# (clang) adds libFuzzer's coverage to everything and builds the targets in tests/fuzz/.
set(RELIEF_SANITIZE "" CACHE STRING "sanitizers for every target, e.g. address,undefined")
option(RELIEF_FUZZ "build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(RELIEF_SANITIZE)
  add_compile_options(-fsanitize=${RELIEF_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${RELIEF_SANITIZE})
endif()
if(RELIEF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RELIEF_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4 even without OpenCV installed;
# relief does not use OpenCV, so drop include folders that do not exist.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_kept "")
foreach(_dir ${_oiio_includes})
  if(EXISTS "${_dir}")
    list(APPEND _oiio_kept "${_dir}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_kept}")
find_package(OpenEXR REQUIRED)
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(renderer)
add_subdirectory(materials)

# What relief and its chart script read at run time, beside the binary (core/install_layout.h):
# copied into build/share/relief, so the build tree has the installed shape, and installed to
# PREFIX/share/relief. Source folder → folder under share/relief:
#   scripts/study_charts.py, scripts/study_charts/  →  scripts/
#   share/report/ (the reports' template, stylesheet and script)  →  report/
file(GLOB_RECURSE _chart_modules RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/scripts/study_charts/*.py)
file(GLOB _report_files RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/share/report/*)
foreach(file scripts/study_charts.py ${_chart_modules} ${_report_files})
  string(REGEX REPLACE "^share/" "" installed ${file})
  configure_file(${file} ${CMAKE_BINARY_DIR}/share/relief/${installed} COPYONLY)
  get_filename_component(folder ${installed} DIRECTORY)
  install(FILES ${file} DESTINATION share/relief/${folder})
endforeach()

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

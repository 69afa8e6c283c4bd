# relief_core: everything but the command line, so tests link the same code the CLI runs.
# Sources are globbed per folder: a new file in renderer/src/<area>/ joins the build.
file(GLOB_RECURSE RELIEF_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER RELIEF_CORE_SOURCES EXCLUDE REGEX "/src/cli/")
file(GLOB RELIEF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)

# The plugin interface is header-only and carries no dependency beyond GLM.
add_library(relief_plugin_api INTERFACE)
target_include_directories(relief_plugin_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(relief_plugin_api INTERFACE glm::glm)

add_library(relief_core STATIC ${RELIEF_CORE_SOURCES})
target_include_directories(relief_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src /usr/include/stb)
target_link_libraries(relief_core PUBLIC relief_plugin_api embree TBB::tbb OpenImageIO::OpenImageIO
  OpenEXR::OpenEXR TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(relief_core PUBLIC
  RELIEF_VERSION="${PROJECT_VERSION}"
  RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RELIEF_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/lib/relief/materials")
target_compile_definitions(relief_core PRIVATE RELIEF_BUILD_PLUGIN_DIR="${RELIEF_PLUGIN_OUTPUT_DIR}")
target_compile_options(relief_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
# report.html's template, stylesheet and script, compiled in (regress/report.cpp) and installed.
include(${PROJECT_SOURCE_DIR}/cmake/ReportFiles.cmake)
relief_embed_files(relief_core report_files FILES ${RELIEF_REPORT_FILES})

add_executable(relief ${RELIEF_CLI_SOURCES})
target_link_libraries(relief PRIVATE relief_core CLI11::CLI11)
install(TARGETS relief RUNTIME DESTINATION bin)

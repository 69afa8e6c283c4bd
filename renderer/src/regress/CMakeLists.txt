# Regression suites: cases, references, the statistics that judge a render against its
# reference, and the report.
relief_layer(regress
  SOURCES distributions.cpp reference.cpp regress_job.cpp report.cpp run.cpp statistics.cpp
    suite.cpp
  LAYERS shard compare render scene image core)
# report.html's template, stylesheet and script, compiled in (report.cpp) and installed.
include(${PROJECT_SOURCE_DIR}/cmake/ReportFiles.cmake)
relief_embed_files(relief_regress report_files FILES ${RELIEF_REPORT_FILES})

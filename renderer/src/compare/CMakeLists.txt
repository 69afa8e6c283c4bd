# Comparing images: RMSE and the other metrics, FLIP, silhouettes, the comparison still, and
# the compare job (`relief compare`: every method rendered and measured, compare.html and the
# layered compare.exr).
relief_layer(compare
  SOURCES compare_job.cpp compare_page.cpp flip.cpp layered_exr.cpp metrics.cpp still.cpp
  LAYERS render scene image core
  LIBRARIES OpenImageIO::OpenImageIO)
# compare.html's template, stylesheet and scripts, compiled in (compare_page.cpp).
include(${PROJECT_SOURCE_DIR}/cmake/ReportFiles.cmake)
relief_embed_files(relief_compare compare_page_files FILES ${RELIEF_COMPARE_PAGE_FILES})

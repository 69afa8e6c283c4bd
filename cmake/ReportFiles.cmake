# The HTML reports' shared files (share/report): the page template, the one stylesheet and the
# page script. regress/report.cpp gets them compiled in (relief_embed_files, header
# report_files.h); scripts/study_charts.py reads them from share/report in the source tree or
# from share/relief/report beside the chart script once copied or installed (top CMakeLists.txt).
include(${CMAKE_CURRENT_LIST_DIR}/EmbedFiles.cmake)
set(RELIEF_REPORT_FILES
  ${PROJECT_SOURCE_DIR}/share/report/page.html
  ${PROJECT_SOURCE_DIR}/share/report/report.css
  ${PROJECT_SOURCE_DIR}/share/report/report.js)
# compare.html (`relief compare`, compare/compare_page.cpp): the same template, stylesheet and
# script, and the viewer's markup and script on top.
set(RELIEF_COMPARE_PAGE_FILES
  ${RELIEF_REPORT_FILES}
  ${PROJECT_SOURCE_DIR}/share/report/compare-viewer.html
  ${PROJECT_SOURCE_DIR}/share/report/compare.js)

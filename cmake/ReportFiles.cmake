# The HTML reports' shared files (share/report): the page template, the one stylesheet and the
# page script. regress/report.cpp gets them compiled in (relief_embed_files, header
# report_files.h); scripts/study_charts.py reads them from share/report in the source tree or
# from <prefix>/share/relief/report once installed, next to the installed chart script.
include(${CMAKE_CURRENT_LIST_DIR}/EmbedFiles.cmake)
set(RELIEF_REPORT_FILES
  ${PROJECT_SOURCE_DIR}/share/report/page.html
  ${PROJECT_SOURCE_DIR}/share/report/report.css
  ${PROJECT_SOURCE_DIR}/share/report/report.js)
install(FILES ${RELIEF_REPORT_FILES} DESTINATION share/relief/report)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/study_charts.py DESTINATION share/relief/scripts)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/study_charts DESTINATION share/relief/scripts
  FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

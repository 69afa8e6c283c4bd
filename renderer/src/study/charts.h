// The study's charts and DIR/index.html come from scripts/study_charts.py (matplotlib), run as
// a child process so users can restyle them without rebuilding relief.
#pragma once
#include <string>

namespace relief {

// The chart script: $RELIEF_STUDY_CHARTS, else installed beside the executable
// (../share/relief/scripts/), else in the build's source tree. Empty when none exists.
std::string findChartScript();

// Runs the chart script on DIR and returns its exit status (127 when it was not found or could
// not start), saying on stderr what went wrong, or with !quiet what it wrote.
int runStudyCharts(const std::string& dir, bool quiet);

}  // namespace relief

// The study's charts and DIR/index.html come from scripts/study_charts.py (matplotlib), run as
// a child process so users can restyle them without rebuilding relief.
#pragma once
#include <string>
#include <vector>

namespace relief {

// The chart script: $RELIEF_STUDY_CHARTS, else the one shipped beside the executable
// (core/install_layout.h). Empty when none exists; `tried` gets the places looked in.
std::string findChartScript(std::vector<std::string>* tried = nullptr);

// Runs the chart script on DIR and returns its exit status (127 when it was not found or could
// not start), saying on stderr what went wrong, or with !quiet what it wrote.
int runStudyCharts(const std::string& dir, bool quiet);

}  // namespace relief

// The study's interactive viewers: for each scene variant, compare.html's viewer
// (compare/compare_page.h) holding the variant's reference and every run of it, so a run's
// thumbnail in index.html opens beside its reference, with its FLIP map and geometric
// mismatches as overlays.
//
//   viewers/<scene key>.html   the reference (layer "reference") and each run (layer = its key)
//   viewers/viewers.json       {"<run key>": "viewers/<scene key>.html#a=<run key>&b=reference"}
//                              for every run with a page, read by the chart script's index.html
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "study/results_file.h"
#include "study/study_plan.h"

namespace relief {

// Browsers cannot parse pages of several hundred MB (as relief compare's --page-budget).
constexpr size_t kStudyViewerBudgetBytes = size_t(256) << 20;

// Writes the pages for the runs of `plan` that have one of `rows` (results.csv's) and a render
// in DIR/renders, against DIR/references; a variant whose page would pass `budgetBytes` gets
// none (a note on stderr unless quiet). Returns the number of pages written.
size_t writeStudyViewers(const StudyPlan& plan, const std::vector<StudyRow>& rows,
                         const std::string& dir, bool quiet,
                         size_t budgetBytes = kStudyViewerBudgetBytes);

// The link of a run's viewer, relative to DIR: "viewers/<scene key>.html#a=<run key>&b=reference"
// with the keys percent-encoded where a URL needs it.
std::string studyViewerLink(const std::string& sceneKey, const std::string& runKey);

}  // namespace relief

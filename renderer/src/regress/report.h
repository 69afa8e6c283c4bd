// What `relief regress` leaves in its output folder:
//   report.html    summary at the top (passed / failed / performance flags / time), failing
//                  cases first, then per case the reference, the new render, the per-pixel z map
//                  and the tile-bias map side by side with every check's figures. One file:
//                  share/report/page.html filled in, with report.css and report.js inline (the
//                  files are compiled in; the study index uses the same three) and results.json
//                  in <script type="application/json" id="report-data">; no external
//                  resources. The PNGs sit next to it in images/, so it opens from file://.
//                  Once every <img> has loaded with naturalWidth > 0 the script sets
//                  <body data-images-ok="true"> (what the browser test reads back).
//   junit.xml      one <testsuite> with a <testcase> per case, <failure> for failures, for CI.
//   results.json   every figure, for scripts.
//   images/        <case>.reference.png, .render.png, .zmap.png, .tiles.png (or .absdiff.png)
//   renders/       <case>.exr, the new render with all its channels
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "regress/statistics.h"
#include "regress/suite.h"

namespace relief::regress {

struct CaseResult {
  const RegressionCase* spec = nullptr;
  bool passed = false;
  std::string error;      // the case could not be compared (no reference, stale reference...)
  bool compared = false;  // `comparison` holds figures
  // The reference is missing, incomplete or unreadable: bad input, the run exits 2.
  bool badReference = false;
  Comparison comparison;
  double seconds = 0;  // build + render (what the performance flag compares)
  double renderSeconds = 0, buildSeconds = 0;
  double referenceSeconds = 0;  // the reference's build + median render, 0 when unknown
  bool perfFlag = false;
  bool sceneChanged = false;  // the scene hash differs from the reference's
  nlohmann::json referenceInfo;
  // Relative to the output folder; empty when not written.
  std::string referencePng, renderPng, mapPng, tilesPng, renderExr;
};

struct RunInfo {
  std::string suiteName, suitePath, referencesDir, outputDir, started, command;
  int threads = 0, jobs = 1;
  double wallSeconds = 0;
};

// Writes images/<case>.*.png and renders/<case>.exr for a compared case and records their
// names in `result`. `reference` may be null (no reference: only the render is written).
void writeCaseImages(const std::string& outDir, CaseResult& result, const Image& render,
                     const Reference* reference);

// The order the report lists cases in: failed, then performance-flagged, then passed, each in
// suite order.
std::vector<const CaseResult*> reportOrder(const std::vector<CaseResult>& results);

std::string htmlReport(const RunInfo& run, const std::vector<CaseResult>& results);
std::string junitXml(const RunInfo& run, const std::vector<CaseResult>& results);
nlohmann::json resultsJson(const RunInfo& run, const std::vector<CaseResult>& results);

// A case's result as JSON and back (spec excepted), so shards run on other machines can be
// merged into the same report: everything the reports read, not the per-pixel maps (whose
// PNGs the shard already wrote).
nlohmann::json caseResultToJson(const CaseResult& result);
CaseResult caseResultFromJson(const nlohmann::json& j, const RegressionCase* spec);

// The three files above, written atomically into run.outputDir.
void writeReports(const RunInfo& run, const std::vector<CaseResult>& results);

// Signed value → display colour for the z maps: 0 black, toward +1 orange (render brighter),
// toward −1 blue (darker), |v| >= 1 yellow / cyan (beyond the critical value), NaN magenta.
std::array<unsigned char, 3> signedMapColour(float v);

}  // namespace relief::regress

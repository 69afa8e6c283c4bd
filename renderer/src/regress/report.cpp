// report.html, junit.xml, results.json and the images they show (see report.h).
#include "regress/report.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/html.h"
#include "image/image_io.h"
#include "report_files.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::regress {

namespace {

std::string fmt(const char* f, double v) {
  return formatString(f, v);
}

void writePng(const std::string& path, int w, int h, const std::vector<unsigned char>& rgb) {
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
    const OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    return out.open(name, spec) && out.write_image(OIIO::TypeDesc::UINT8, rgb.data()) &&
           out.close();
  });
}

std::string statusWord(const CaseResult& r) {
  if (!r.passed) return "FAIL";
  return r.perfFlag ? "SLOW" : "PASS";
}

std::string statusClass(const CaseResult& r) {
  if (!r.passed) return "fail";
  return r.perfFlag ? "slow" : "pass";
}

std::string settingsLine(const RegressionCase& c) {
  std::ostringstream ss;
  ss << c.width << "&times;" << c.height << ", " << c.spp << " spp, " << escapeHtml(c.integrator)
     << ", relief " << escapeHtml(c.relief) << ", seed " << c.seed << ", "
     << (c.tolerance.mode == Tolerance::Mode::Absolute ? "absolute (idiff) mode"
                                                       : "statistical mode");
  return ss.str();
}

// The message of a failed case: the error, else its failed decisive checks.
std::string failureMessage(const CaseResult& r) {
  if (!r.error.empty()) return r.error;
  std::string msg;
  for (const auto& c : r.comparison.checks)
    if (c.decisive && !c.passed) msg += (msg.empty() ? "" : "; ") + c.name + ": " + c.summary;
  return msg;
}

std::string perfText(const CaseResult& r) {
  if (!(r.referenceSeconds > 0)) return fmt("%.2f s", r.seconds) + " (no reference time)";
  return fmt("%.2f s", r.seconds) + fmt(" vs %.2f s reference", r.referenceSeconds) +
         fmt(" (%.2fx", r.seconds / r.referenceSeconds) +
         fmt(", flagged above %.2gx", r.spec->perfFactor) + fmt(" + %.2g s)", r.spec->perfSlack);
}

void caseSection(std::ostringstream& h, const CaseResult& r) {
  const RegressionCase& c = *r.spec;
  const std::string cls = statusClass(r);
  h << "<section class=\"case " << cls << "\" id=\"case-" << escapeHtml(c.name) << "\">\n";
  h << "<h2><span class=\"badge " << cls << "\">" << statusWord(r) << "</span> "
    << escapeHtml(c.name) << "</h2>\n";
  if (!c.description.empty()) h << "<div>" << escapeHtml(c.description) << "</div>\n";
  h << "<div class=\"meta\">" << escapeHtml(c.sceneLabel) << " &middot; " << settingsLine(c)
    << "</div>\n";
  if (!r.passed) h << "<div class=\"failures\">" << escapeHtml(failureMessage(r)) << "</div>\n";
  if (r.perfFlag)
    h << "<div class=\"failures slow\">Performance regression (reported, not failed): "
      << escapeHtml(perfText(r)) << "</div>\n";
  if (r.sceneChanged)
    h << "<div class=\"meta\">The scene differs from the one the reference was made from (hash "
      << escapeHtml(r.referenceInfo.is_object() ? r.referenceInfo.value("scene_hash", "?") : "?")
      << " &rarr; " << escapeHtml(c.hash)
      << "); if the change is intended, run <code>relief regress SUITE --update --filter "
      << escapeHtml(c.name) << "</code>.</div>\n";

  const bool absolute = c.tolerance.mode == Tolerance::Mode::Absolute;
  const Comparison& cmp = r.comparison;
  h << "<div class=\"images\">\n";
  // `caption` is HTML (it may hold entities); the alt text is the file name.
  auto figure = [&](const std::string& src, const std::string& caption) {
    if (src.empty()) return;
    h << "<figure><img src=\"" << escapeHtml(src) << "\" alt=\""
      << escapeHtml(fs::path(src).filename().string()) << "\"><figcaption>" << caption
      << "</figcaption></figure>\n";
  };
  const json info = r.referenceInfo.is_object() ? r.referenceInfo : json::object();
  figure(r.referencePng, "reference: " + std::to_string(info.value("reference_spp", 0)) + " spp (" +
                             std::to_string(info.value("replicas", 0)) + " replicas)");
  figure(r.renderPng, "render: " + std::to_string(c.spp) + " spp, seed " + std::to_string(c.seed));
  if (absolute)
    figure(r.mapPng, "|render &minus; reference| (max over R G B A), magma, full scale at fail = " +
                         fmt("%g", c.tolerance.fail));
  else
    figure(r.mapPng, "per-pixel z, full colour at the critical " + fmt("%.2f", cmp.pixelCritical) +
                         "; yellow/cyan beyond it");
  figure(r.tilesPng, "tile bias: z / critical per tile (" + std::to_string(cmp.tilesX) + "&times;" +
                         std::to_string(cmp.tilesY) + "); yellow/cyan = biased tile");
  h << "</div>\n";
  if (!r.mapPng.empty() && !absolute)
    h << "<div class=\"meta legend\">z maps:<span style=\"background:#f95a19\"></span>render "
         "brighter<span style=\"background:#3380ff\"></span>darker<span "
         "style=\"background:#ffff00\"></span><span style=\"background:#00ffff\"></span>beyond the "
         "critical value<span style=\"background:#ff00ff\"></span>NaN/Inf</div>\n";

  if (r.compared) {
    h << "<table><tr><th>check</th><th>result</th><th>figures</th></tr>\n";
    for (const auto& ch : cmp.checks) {
      const std::string cell = !ch.decisive ? "info" : (ch.passed ? "yes" : "no");
      const std::string word = ch.passed ? "pass" : "fail";
      h << "<tr><td>" << escapeHtml(ch.name) << "</td><td class=\"" << cell << "\">" << word
        << (ch.decisive ? "" : " (information)") << "</td><td>" << escapeHtml(ch.summary)
        << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<table>";
  h << "<tr><th>time</th><td>" << escapeHtml(perfText(r)) << fmt("; %.2f s render", r.renderSeconds)
    << fmt(", %.2f s set-up", r.buildSeconds) << "</td></tr>\n";
  if (r.referenceInfo.is_object()) {
    const json& info = r.referenceInfo;
    h << "<tr><th>reference</th><td>" << info.value("replicas", 0) << " replicas &times; " << c.spp
      << " spp, made " << escapeHtml(info.value("created", "?")) << " by relief "
      << escapeHtml(info.value("relief_version", "?")) << ", scene hash "
      << escapeHtml(info.value("scene_hash", "?")) << (r.sceneChanged ? " (differs)" : " (same)")
      << "</td></tr>\n";
  }
  h << "</table>\n</section>\n";
}

}  // namespace

std::array<unsigned char, 3> signedMapColour(float v) {
  auto byte = [](float x) { return (unsigned char)std::clamp(int(x * 255.0f + 0.5f), 0, 255); };
  if (std::isnan(v)) return {255, 0, 255};
  if (v >= 1) return {255, 255, 0};
  if (v <= -1) return {0, 255, 255};
  const float t = std::sqrt(std::fabs(v));
  if (v > 0) return {byte(0.98f * t), byte(0.35f * t), byte(0.1f * t)};
  return {byte(0.2f * t), byte(0.5f * t), byte(1.0f * t)};
}

void writeCaseImages(const std::string& outDir, CaseResult& r, const Image& render,
                     const Reference* reference) {
  const std::string name = r.spec->name;
  const fs::path images = fs::path(outDir) / "images", renders = fs::path(outDir) / "renders";
  std::error_code ec;
  fs::create_directories(images, ec);
  fs::create_directories(renders, ec);
  writeImage(render, (renders / (name + ".exr")).string());
  r.renderExr = "renders/" + name + ".exr";
  // The PNGs without the EXR's attributes: its oiio:ColorSpace "Linear" would override the
  // sRGB encoding writeImage applies (and browsers would show the images washed out).
  auto displayCopy = [](const Image& img) {
    Image copy = img;
    copy.metadata.clear();
    return copy;
  };
  writeImage(displayCopy(render), (images / (name + ".render.png")).string());
  r.renderPng = "images/" + name + ".render.png";
  if (!reference) return;
  writeImage(displayCopy(reference->mean), (images / (name + ".reference.png")).string());
  r.referencePng = "images/" + name + ".reference.png";
  if (!r.compared) return;

  const Comparison& cmp = r.comparison;
  const int w = cmp.width, h = cmp.height;
  std::vector<unsigned char> rgb(size_t(w) * h * 3);
  if (r.spec->tolerance.mode == Tolerance::Mode::Absolute) {
    const Image heat = errorHeatmap(cmp.absoluteError, w, h, float(r.spec->tolerance.fail));
    for (size_t i = 0; i < rgb.size(); ++i)
      rgb[i] = (unsigned char)std::clamp(int(heat.pixels[i] * 255.0f + 0.5f), 0, 255);
    writePng((images / (name + ".absdiff.png")).string(), w, h, rgb);
    r.mapPng = "images/" + name + ".absdiff.png";
  } else {
    for (size_t p = 0; p < size_t(w) * h; ++p) {
      const auto c = signedMapColour(float(cmp.pixelZ[p] / cmp.pixelCritical));
      std::copy(c.begin(), c.end(), &rgb[3 * p]);
    }
    writePng((images / (name + ".zmap.png")).string(), w, h, rgb);
    r.mapPng = "images/" + name + ".zmap.png";
  }
  // The tile map at the render's size, so it lines up with the other images.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int tx = 0, ty = 0;
      while (tx + 1 < cmp.tilesX && (tx + 1) * w / cmp.tilesX <= x) ++tx;
      while (ty + 1 < cmp.tilesY && (ty + 1) * h / cmp.tilesY <= y) ++ty;
      const auto c = signedMapColour(cmp.tileZ[size_t(ty) * cmp.tilesX + tx]);
      std::copy(c.begin(), c.end(), &rgb[(size_t(y) * w + x) * 3]);
    }
  writePng((images / (name + ".tiles.png")).string(), w, h, rgb);
  r.tilesPng = "images/" + name + ".tiles.png";
}

std::vector<const CaseResult*> reportOrder(const std::vector<CaseResult>& results) {
  std::vector<const CaseResult*> order;
  for (int pass = 0; pass < 3; ++pass)
    for (const auto& r : results) {
      const int rank = !r.passed ? 0 : (r.perfFlag ? 1 : 2);
      if (rank == pass) order.push_back(&r);
    }
  return order;
}

namespace {

std::string reportFile(std::string_view name) {
  const std::string_view contents = embedded::report_files(name);
  if (contents.empty())
    throw std::logic_error("report file " + std::string(name) + " not embedded");
  return std::string(contents);
}

std::string htmlPage(const std::string& page, const std::string& title, const std::string& content,
                     const json& data) {
  return fillTemplate(reportFile("page.html"), {{"title", escapeHtml(title)},
                                                {"page", page},
                                                {"style", reportFile("report.css")},
                                                {"content", content},
                                                {"data", scriptSafeJson(data)},
                                                {"script", reportFile("report.js")}});
}

}  // namespace

std::string htmlReport(const RunInfo& run, const std::vector<CaseResult>& results) {
  int failed = 0, slow = 0;
  for (const auto& r : results) {
    failed += !r.passed;
    slow += r.perfFlag;
  }
  const int passed = int(results.size()) - failed;
  std::ostringstream h;
  h << "<h1>relief regress: " << escapeHtml(run.suiteName) << "</h1>\n";
  h << "<div class=\"summary " << (failed ? "fail" : "pass") << "\" id=\"summary\"><b>"
    << (failed ? "FAILED" : "PASSED") << "</b> &mdash; " << results.size() << " cases: " << passed
    << " passed, " << failed << " failed, " << slow << " performance flag" << (slow == 1 ? "" : "s")
    << " &middot; " << fmt("%.1f s", run.wallSeconds) << " total</div>\n";
  h << "<div class=\"meta\">suite <code>" << escapeHtml(run.suitePath)
    << "</code> &middot; references <code>" << escapeHtml(run.referencesDir)
    << "</code> &middot; relief " << RELIEF_VERSION << " &middot; " << escapeHtml(run.started)
    << " &middot; " << run.jobs << " job(s), "
    << (run.threads > 0 ? std::to_string(run.threads) : std::string("all")) << " thread(s)</div>\n";
  h << "<table id=\"cases\"><tr><th>status</th><th>case</th><th>settings</th><th>time</th>"
       "<th>why</th></tr>\n";
  for (const CaseResult* r : reportOrder(results)) {
    h << "<tr><td><span class=\"badge " << statusClass(*r) << "\">" << statusWord(*r)
      << "</span></td><td><a href=\"#case-" << escapeHtml(r->spec->name) << "\">"
      << escapeHtml(r->spec->name) << "</a></td><td>" << settingsLine(*r->spec) << "</td><td>"
      << fmt("%.2f s", r->seconds)
      << (r->referenceSeconds > 0 ? fmt(" (%.2fx)", r->seconds / r->referenceSeconds) : "")
      << "</td><td>"
      << escapeHtml(!r->passed ? failureMessage(*r)
                               : (r->perfFlag ? "slower than the reference: " + perfText(*r) : ""))
      << "</td></tr>\n";
  }
  h << "</table>\n";
  for (const CaseResult* r : reportOrder(results)) caseSection(h, *r);
  h << "<div class=\"meta\">How the checks work: tests/regression/README.md. Command: <code>"
    << escapeHtml(run.command) << "</code></div>";
  const std::string title =
      "relief regress: " + run.suiteName + " — " + (failed ? "FAILED" : "passed");
  return htmlPage("regress", title, h.str(), resultsJson(run, results));
}

std::string junitXml(const RunInfo& run, const std::vector<CaseResult>& results) {
  int failed = 0;
  for (const auto& r : results) failed += !r.passed;
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x << "<testsuite name=\"relief-regress." << escapeHtml(run.suiteName) << "\" tests=\""
    << results.size() << "\" failures=\"" << failed << "\" errors=\"0\" skipped=\"0\" time=\""
    << fmt("%.3f", run.wallSeconds) << "\" timestamp=\"" << escapeHtml(run.started) << "\">\n";
  for (const auto& r : results) {
    x << "  <testcase name=\"" << escapeHtml(r.spec->name) << "\" classname=\"regress."
      << escapeHtml(run.suiteName) << "\" time=\"" << fmt("%.3f", r.seconds) << "\"";
    std::string out;
    if (r.perfFlag) out += "performance regression (reported, not failed): " + perfText(r) + "\n";
    if (r.compared)
      for (const auto& c : r.comparison.checks)
        out += c.name + (c.passed ? " pass: " : " FAIL: ") + c.summary + "\n";
    if (r.passed && out.empty()) {
      x << "/>\n";
      continue;
    }
    x << ">\n";
    if (!r.passed) {
      const std::string msg = failureMessage(r);
      x << "    <failure message=\"" << escapeHtml(msg) << "\" type=\"regression\">"
        << escapeHtml(msg) << "</failure>\n";
    }
    if (!out.empty()) x << "    <system-out>" << escapeHtml(out) << "</system-out>\n";
    x << "  </testcase>\n";
  }
  x << "</testsuite>\n";
  return x.str();
}

json caseResultToJson(const CaseResult& r) {
  const Comparison& c = r.comparison;
  json checks = json::array();
  for (const auto& ch : c.checks) checks.push_back({ch.name, ch.passed, ch.decisive, ch.summary});
  // NaN and infinities do not survive JSON: store them as strings.
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(std::to_string(v)); };
  auto arr = [&](const double* v, int n) {
    json a = json::array();
    for (int i = 0; i < n; ++i) a.push_back(num(v[i]));
    return a;
  };
  return {
      {"name", r.spec ? r.spec->name : ""},
      {"passed", r.passed},
      {"error", r.error},
      {"compared", r.compared},
      {"bad_reference", r.badReference},
      {"seconds", r.seconds},
      {"render_s", r.renderSeconds},
      {"build_s", r.buildSeconds},
      {"reference_s", r.referenceSeconds},
      {"perf_flag", r.perfFlag},
      {"scene_changed", r.sceneChanged},
      {"reference_info", r.referenceInfo},
      {"images", {r.referencePng, r.renderPng, r.mapPng, r.tilesPng, r.renderExr}},
      {"comparison",
       {{"passed", c.passed},
        {"checks", checks},
        {"size", {c.width, c.height}},
        {"nonfinite", {c.nonFinitePixels, c.firstNonFiniteX, c.firstNonFiniteY}},
        {"coverage", {c.coverageCertainPixels, c.coverageMismatchPixels}},
        {"surface", {c.surfaceChecked, c.surfaceCertainPixels, c.surfaceMismatchPixels}},
        {"film_to_replica_variance", num(c.filmToReplicaVariance)},
        {"outlier_terms", c.outlierTerms},
        {"noise_ratio", num(c.noiseRatio)},
        {"pixels", {num(c.pixelCritical), c.pixelsFailed, c.pixelsAllowed, num(c.maxAbsPixelZ)}},
        {"pixels_t",
         {num(c.pixelLevel), num(c.pixelDof), num(c.pixelsExpected), c.pixelsExplained}},
        {"mean_critical", num(c.meanCritical)},
        {"mean_dof", num(c.meanDof)},
        {"mean_reference", arr(c.meanReference, 4)},
        {"mean_render", arr(c.meanRender, 4)},
        {"mean_z", arr(c.meanZ, 4)},
        {"mean_relative_difference", arr(c.meanRelativeDifference, 3)},
        {"tiles", {c.tilesX, c.tilesY, num(c.tileCritical), c.tilesFailed, num(c.maxTileExcess)}},
        {"absolute", {c.absoluteFailPixels, num(c.absoluteMaxError)}}}}};
}

CaseResult caseResultFromJson(const json& j, const RegressionCase* spec) {
  auto num = [](const json& v) {
    return v.is_string() ? std::strtod(v.get<std::string>().c_str(), nullptr) : v.get<double>();
  };
  CaseResult r;
  r.spec = spec;
  r.passed = j.at("passed");
  r.error = j.at("error");
  r.compared = j.at("compared");
  r.badReference = j.value("bad_reference", false);
  r.seconds = j.at("seconds");
  r.renderSeconds = j.at("render_s");
  r.buildSeconds = j.at("build_s");
  r.referenceSeconds = j.at("reference_s");
  r.perfFlag = j.at("perf_flag");
  r.sceneChanged = j.at("scene_changed");
  r.referenceInfo = j.at("reference_info");
  const json& im = j.at("images");
  r.referencePng = im[0];
  r.renderPng = im[1];
  r.mapPng = im[2];
  r.tilesPng = im[3];
  r.renderExr = im[4];
  const json& cj = j.at("comparison");
  Comparison& c = r.comparison;
  c.passed = cj.at("passed");
  for (const auto& ch : cj.at("checks")) c.checks.push_back({ch[0], ch[1], ch[2], ch[3]});
  c.width = cj["size"][0];
  c.height = cj["size"][1];
  c.nonFinitePixels = cj["nonfinite"][0];
  c.firstNonFiniteX = cj["nonfinite"][1];
  c.firstNonFiniteY = cj["nonfinite"][2];
  c.coverageCertainPixels = cj["coverage"][0];
  c.coverageMismatchPixels = cj["coverage"][1];
  if (cj.contains("surface")) {
    c.surfaceChecked = cj["surface"][0];
    c.surfaceCertainPixels = cj["surface"][1];
    c.surfaceMismatchPixels = cj["surface"][2];
  }
  c.filmToReplicaVariance = num(cj["film_to_replica_variance"]);
  c.outlierTerms = cj["outlier_terms"];
  c.noiseRatio = num(cj["noise_ratio"]);
  c.pixelCritical = num(cj["pixels"][0]);
  c.pixelsFailed = cj["pixels"][1];
  c.pixelsAllowed = cj["pixels"][2];
  c.maxAbsPixelZ = num(cj["pixels"][3]);
  c.pixelLevel = num(cj["pixels_t"][0]);
  c.pixelDof = num(cj["pixels_t"][1]);
  c.pixelsExpected = num(cj["pixels_t"][2]);
  c.pixelsExplained = cj["pixels_t"][3];
  c.meanCritical = num(cj["mean_critical"]);
  c.meanDof = num(cj["mean_dof"]);
  for (int i = 0; i < 4; ++i) {
    c.meanReference[i] = num(cj["mean_reference"][i]);
    c.meanRender[i] = num(cj["mean_render"][i]);
    c.meanZ[i] = num(cj["mean_z"][i]);
  }
  for (int i = 0; i < 3; ++i) c.meanRelativeDifference[i] = num(cj["mean_relative_difference"][i]);
  c.tilesX = cj["tiles"][0];
  c.tilesY = cj["tiles"][1];
  c.tileCritical = num(cj["tiles"][2]);
  c.tilesFailed = cj["tiles"][3];
  c.maxTileExcess = num(cj["tiles"][4]);
  c.absoluteFailPixels = cj["absolute"][0];
  c.absoluteMaxError = num(cj["absolute"][1]);
  return r;
}

json resultsJson(const RunInfo& run, const std::vector<CaseResult>& results) {
  json j;
  j["suite"] = run.suiteName;
  j["suite_file"] = run.suitePath;
  j["references"] = run.referencesDir;
  j["started"] = run.started;
  j["wall_s"] = run.wallSeconds;
  j["relief_version"] = RELIEF_VERSION;
  int failed = 0;
  for (const auto& r : results) failed += !r.passed;
  j["cases"] = results.size();
  j["failed"] = failed;
  json cases = json::array();
  for (const auto& r : results) {
    const Comparison& c = r.comparison;
    json cj{{"name", r.spec->name},
            {"passed", r.passed},
            {"error", r.error},
            {"bad_reference", r.badReference},
            {"seconds", r.seconds},
            {"render_s", r.renderSeconds},
            {"build_s", r.buildSeconds},
            {"reference_s", r.referenceSeconds},
            {"perf_flag", r.perfFlag},
            {"scene_changed", r.sceneChanged},
            {"settings", r.spec->settings()},
            {"seed", r.spec->seed},
            {"images",
             {{"reference", r.referencePng},
              {"render", r.renderPng},
              {"map", r.mapPng},
              {"tiles", r.tilesPng}}}};
    if (r.compared) {
      json checks = json::array();
      for (const auto& ch : c.checks)
        checks.push_back({{"name", ch.name},
                          {"passed", ch.passed},
                          {"decisive", ch.decisive},
                          {"summary", ch.summary}});
      auto finiteOr = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
      cj["checks"] = checks;
      cj["figures"] = {
          {"nonfinite_pixels", c.nonFinitePixels},
          {"coverage_certain_pixels", c.coverageCertainPixels},
          {"coverage_mismatch_pixels", c.coverageMismatchPixels},
          {"surface_certain_pixels", c.surfaceCertainPixels},
          {"surface_mismatch_pixels", c.surfaceMismatchPixels},
          {"pixel_critical", c.pixelCritical},
          {"pixels_failed", c.pixelsFailed},
          {"pixels_allowed", c.pixelsAllowed},
          {"pixels_expected", c.pixelsExpected},
          {"pixel_dof", c.pixelDof},
          {"pixels_explained", c.pixelsExplained},
          {"max_abs_pixel_z", finiteOr(c.maxAbsPixelZ)},
          {"mean_z",
           {finiteOr(c.meanZ[0]), finiteOr(c.meanZ[1]), finiteOr(c.meanZ[2]),
            finiteOr(c.meanZ[3])}},
          {"mean_critical", c.meanCritical},
          {"mean_relative_difference",
           {finiteOr(c.meanRelativeDifference[0]), finiteOr(c.meanRelativeDifference[1]),
            finiteOr(c.meanRelativeDifference[2])}},
          {"tiles_failed", c.tilesFailed},
          {"max_tile_excess", finiteOr(c.maxTileExcess)},
          {"absolute_fail_pixels", c.absoluteFailPixels},
          {"absolute_max_error", finiteOr(c.absoluteMaxError)}};
    }
    cases.push_back(cj);
  }
  j["results"] = cases;
  return j;
}

void writeReports(const RunInfo& run, const std::vector<CaseResult>& results) {
  const fs::path dir(run.outputDir);
  writeFileAtomically((dir / "report.html").string(), htmlReport(run, results));
  writeFileAtomically((dir / "junit.xml").string(), junitXml(run, results));
  writeFileAtomically((dir / "results.json").string(), resultsJson(run, results).dump(2) + "\n");
}

}  // namespace relief::regress

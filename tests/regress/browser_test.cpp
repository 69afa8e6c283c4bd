// report.html in a real browser: headless Chromium loads a report from file:// (a passing, a
// failing and an absolute-mode case), and the page must have rendered: every <img> loaded with
// pixels (the page's own script sets <body data-images-ok="true">, read back with --dump-dom),
// nothing on the console (--enable-logging=stderr --v=0 prints each console message as a
// "CONSOLE" line), and a screenshot that is not blank. A second test breaks a report on
// purpose (a missing image, a console error) to show the checks can fail. RegressReportPage
// needs no browser: the page is share/report/page.html filled in with the one stylesheet the
// study index uses too (tests/scripts checks the study side) and results.json embedded.
//
// Chromium is Debian's `chromium` package (scripts/install-deps.sh). Without it these tests
// FAIL, saying so: a skipped browser test would pass CI with the page never looked at.
#include "support/browser.h"

#include <gtest/gtest.h>

#include <set>

#include "core/html.h"
#include "image/image_io.h"
#include "regress/regress_helpers.h"
#include "regress/report.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A report with a failing case, a passing case and an absolute-mode case (12 images).
fs::path makeReport(const TempDir& dir) {
  json suite = tinySuite();
  suite["cases"].push_back(
      {{"name", "ball-absolute"},
       {"scene", "studio"},
       {"integrator", "whitted"},
       {"tolerance", {{"mode", "absolute"}, {"fail", 0.5}, {"failpercent", 5}}}});
  const std::string path = writeSceneFile(dir / "suite.json", suite);
  const ProcessResult u = runRelief({"regress", path, "--update"}, 120);
  EXPECT_EQ(u.exitCode, 0) << u.describe();
  suite["cases"][0]["patch"] = {{"materials", {{"floor", {{"color", {0.2, 0.2, 0.2}}}}}}};
  writeSceneFile(dir / "suite.json", suite);
  const ProcessResult r = runRelief({"regress", path, "-o", (dir / "out").string()}, 120);
  EXPECT_EQ(r.exitCode, 1) << "one case was changed on purpose: " << r.describe();
  return dir / "out" / "report.html";
}

// The text between `open` and the next `close` after it, or "" when `open` is missing.
std::string between(const std::string& text, const std::string& open, const std::string& close) {
  const size_t start = text.find(open);
  if (start == std::string::npos) return "";
  const size_t end = text.find(close, start + open.size());
  return text.substr(start + open.size(), end - start - open.size());
}

TEST(RegressReportPage, UsesTheSharedStylesheetAndEmbedsResultsJson) {
  TempDir dir("relief-report-page");
  const fs::path report = makeReport(dir);
  const std::string html = readFileBytes(report);
  const fs::path share = fs::path(RELIEF_SOURCE_DIR) / "share" / "report";
  const std::string css = readFileBytes(share / "report.css");
  ASSERT_FALSE(css.empty());
  EXPECT_EQ(between(html, "<style>", "</style>"), css);
  EXPECT_EQ(html.find("<style>", html.find("<style>") + 1), std::string::npos) << "one <style>";
  EXPECT_NE(html.find(readFileBytes(share / "report.js")), std::string::npos);
  EXPECT_NE(html.find("<body class=\"regress\">"), std::string::npos);
  EXPECT_EQ(html.find("{{"), std::string::npos) << "a placeholder left unfilled";
  const std::string data =
      between(html, "<script type=\"application/json\" id=\"report-data\">", "</script>");
  ASSERT_FALSE(data.empty());
  EXPECT_EQ(json::parse(data), json::parse(readFileBytes(dir / "out" / "results.json")));
  // The markup's classes are the stylesheet's.
  for (const char* cls : {"summary", "badge", "case", "images", "failures", "meta"}) {
    EXPECT_NE(html.find("class=\"" + std::string(cls)), std::string::npos) << cls;
    EXPECT_NE(css.find("." + std::string(cls)), std::string::npos) << cls;
  }
}

TEST(RegressReportPage, FillTemplateReplacesEachPlaceholderOnce) {
  EXPECT_EQ(fillTemplate("a{{x}}b{{y}}{{x}}", {{"x", "<1>"}, {"y", "{{x}}"}}), "a<1>b{{x}}<1>");
  EXPECT_EQ(fillTemplate("no fields", {}), "no fields");
  EXPECT_THROW(fillTemplate("{{missing}}", {{"x", ""}}), std::logic_error);
}

TEST(RegressReportBrowser, ReportRendersInHeadlessChromium) {
  const std::string binary = findChromium();
  ASSERT_FALSE(binary.empty()) << noChromiumMessage("report.html");
  TempDir dir("relief-browser");
  const fs::path report = makeReport(dir);
  ASSERT_TRUE(fs::exists(report));

  TempDir profile("relief-chromium");
  const ProcessResult dom = runHeadlessChromium(binary, profile, {"--dump-dom"}, fileUrl(report));
  ASSERT_TRUE(dom.exited && dom.exitCode == 0) << dom.describe();
  EXPECT_EQ(attribute(dom.out, "data-images-ok"), "true")
      << "broken: " << attribute(dom.out, "data-images-broken");
  EXPECT_EQ(attribute(dom.out, "data-images-total"), "12");
  EXPECT_EQ(attribute(dom.out, "data-images-loaded"), "12");
  EXPECT_NE(dom.out.find("id=\"summary\""), std::string::npos);
  for (const auto& line : consoleLines(dom.err)) ADD_FAILURE() << "console: " << line;

  const fs::path shot = dir / "report.png";
  const ProcessResult s = runHeadlessChromium(
      binary, profile, {"--window-size=1200,1400", "--screenshot=" + shot.string()},
      fileUrl(report));
  ASSERT_TRUE(s.exited && s.exitCode == 0) << s.describe();
  ASSERT_TRUE(fs::exists(shot)) << s.describe();
  const Image png = readImage(shot.string());
  EXPECT_EQ(png.width, 1200);
  EXPECT_EQ(png.height, 1400);
  // Not a blank page: text, badges and renders give many distinct colours.
  EXPECT_GT(distinctColours(png), 200u);
  for (const auto& line : consoleLines(s.err)) ADD_FAILURE() << "console: " << line;
}

TEST(RegressReportBrowser, BrokenImagesAndConsoleErrorsAreSeen) {
  const std::string binary = findChromium();
  ASSERT_FALSE(binary.empty()) << noChromiumMessage("report.html");
  TempDir dir("relief-browser");
  const fs::path report = makeReport(dir);
  fs::remove(dir / "out" / "images" / "ball-path.zmap.png");
  std::string html = readFileBytes(report);
  html.insert(html.find("</body>"), "<script>console.error('deliberate');</script>\n");
  writeTextFile(dir / "out" / "broken.html", html);
  TempDir profile("relief-chromium");
  const ProcessResult dom =
      runHeadlessChromium(binary, profile, {"--dump-dom"}, fileUrl(dir / "out" / "broken.html"));
  ASSERT_TRUE(dom.exited && dom.exitCode == 0) << dom.describe();
  EXPECT_EQ(attribute(dom.out, "data-images-ok"), "false");
  EXPECT_EQ(attribute(dom.out, "data-images-loaded"), "11");
  EXPECT_EQ(attribute(dom.out, "data-images-broken"), "images/ball-path.zmap.png");
  const auto lines = consoleLines(dom.err);
  ASSERT_EQ(lines.size(), 1u) << dom.err;
  EXPECT_NE(lines[0].find("deliberate"), std::string::npos);
}

}  // namespace
}  // namespace relief::test

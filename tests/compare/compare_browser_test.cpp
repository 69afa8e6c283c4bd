// compare.html in a real browser, the way tests/regress/browser_test.cpp checks report.html:
// headless Chromium opens the page from file:// (no server: the pixels are inside the page),
// nothing may reach the console, and the viewer must have drawn. Its script records what the
// canvas shows in <body data-viewer-*> (read back with --dump-dom); the URL's #hash picks the
// method, exposure and overlay, so loading the page with different hashes shows that the
// controls change the drawn pixels. A screenshot must not be blank.
//
// Chromium is Debian's `chromium` package (scripts/install-deps.sh). Without it these tests
// FAIL, saying so, as report.html's do.
#include <gtest/gtest.h>

#include <set>

#include "compare/compare_outputs_helpers.h"
#include "image/image_io.h"
#include "regress/regress_helpers.h"
#include "support/browser.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

class CompareBrowser : public CompareOutputs {
 protected:
  void SetUp() override {
    CompareOutputs::SetUp();
    binary_ = findChromium();
    ASSERT_FALSE(binary_.empty()) << noChromiumMessage("compare.html");
  }
  // Chromium headless at 1200×900 opening `page` with `hash`.
  ProcessResult chromium(std::vector<std::string> extra, const fs::path& page,
                         const std::string& hash = "") {
    extra.push_back("--window-size=1200,900");
    return runHeadlessChromium(binary_, profile_, extra, fileUrl(page, hash));
  }
  // The page's <body data-viewer-*> attributes after loading it with `hash`.
  std::map<std::string, std::string> viewerState(const fs::path& page, const std::string& hash) {
    const ProcessResult dom = chromium({"--dump-dom"}, page, hash);
    EXPECT_TRUE(dom.exited && dom.exitCode == 0) << dom.describe();
    for (const auto& line : consoleLines(dom.err)) ADD_FAILURE() << hash << " console: " << line;
    std::map<std::string, std::string> state;
    for (const char* key : {"ready", "layers", "a", "checksum", "lit", "pixels"})
      state[key] = attribute(dom.out, std::string("data-viewer-") + key);
    return state;
  }
  std::string binary_;
  TempDir profile_{"relief-chromium"};
};

TEST_F(CompareBrowser, ViewerDrawsAndItsControlsChangeThePixels) {
  const fs::path page = runCompare() / "compare.html";
  ASSERT_TRUE(fs::exists(page));
  const auto shown = viewerState(page, "#a=none&split=100");
  ASSERT_EQ(shown.at("ready"), "true") << "the viewer's script did not finish";
  EXPECT_EQ(shown.at("layers"), "4");
  EXPECT_EQ(shown.at("a"), "none");
  const long lit = std::stol(shown.at("lit")), pixels = std::stol(shown.at("pixels"));
  EXPECT_GT(lit, pixels / 4) << "the canvas is mostly black";

  const auto other = viewerState(page, "#a=displacement&split=100");
  EXPECT_EQ(other.at("a"), "displacement");
  EXPECT_NE(other.at("checksum"), shown.at("checksum")) << "switching method changed nothing";
  const auto brighter = viewerState(page, "#a=none&split=100&exposure=2");
  EXPECT_NE(brighter.at("checksum"), shown.at("checksum")) << "exposure changed nothing";
  const auto flip = viewerState(page, "#a=bump&split=100&overlay=flip");
  const auto bump = viewerState(page, "#a=bump&split=100");
  EXPECT_NE(flip.at("checksum"), bump.at("checksum")) << "the FLIP overlay changed nothing";
  const auto split = viewerState(page, "#a=none&b=displacement&split=50");
  EXPECT_NE(split.at("checksum"), shown.at("checksum"));
  EXPECT_NE(split.at("checksum"), other.at("checksum"));
  // The same state draws the same pixels: the checksums measure the picture, not the run.
  EXPECT_EQ(viewerState(page, "#a=none&split=100").at("checksum"), shown.at("checksum"));
}

TEST_F(CompareBrowser, ScreenshotIsNotBlank) {
  const fs::path page = runCompare() / "compare.html";
  const fs::path shot = dir_ / "compare-html.png";
  const ProcessResult s = chromium({"--screenshot=" + shot.string()}, page);
  ASSERT_TRUE(s.exited && s.exitCode == 0) << s.describe();
  ASSERT_TRUE(fs::exists(shot)) << s.describe();
  const Image png = readImage(shot.string());
  EXPECT_EQ(png.width, 1200);
  EXPECT_EQ(png.height, 900);
  EXPECT_GT(distinctColours(png), 200u);
  for (const auto& line : consoleLines(s.err)) ADD_FAILURE() << "console: " << line;
}

}  // namespace
}  // namespace relief::test

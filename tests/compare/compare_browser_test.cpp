// compare.html in a real browser, the way tests/regress/browser_test.cpp checks report.html:
// headless Chromium opens the page from file:// (no server: the pixels are inside the page),
// nothing may reach the console, and the viewer must have drawn. Its script records what the
// canvas shows in <body data-viewer-*> (read back with --dump-dom); the URL's #hash picks the
// method, exposure and overlay, so loading the page with different hashes shows that the
// controls change the drawn pixels. A screenshot must not be blank.
//
// Chromium is Debian's `chromium` package (scripts/install-deps.sh). Without it the browser
// tests are skipped, saying so.
#include <gtest/gtest.h>

#include <set>

#include "compare/compare_outputs_helpers.h"
#include "image/image_io.h"
#include "regress/regress_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

std::string findChromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string path = findOnPath(name);
    if (!path.empty()) return path;
  }
  return "";
}

constexpr const char* kNoChromium =
    "headless Chromium is needed to test compare.html and was not found on PATH (chromium, "
    "chromium-browser or google-chrome): install it with `apt-get install -y chromium` "
    "(scripts/install-deps.sh lists it)";

class CompareBrowser : public CompareOutputs {
 protected:
  void SetUp() override {
    CompareOutputs::SetUp();
    binary_ = findChromium();
    if (binary_.empty()) GTEST_SKIP() << kNoChromium;
  }
  // Chromium headless with a private profile, console messages on stderr as "CONSOLE" lines.
  ProcessResult chromium(const std::vector<std::string>& extra, const fs::path& page,
                         const std::string& hash = "") {
    std::vector<std::string> args = {"--headless",
                                     "--no-sandbox",
                                     "--disable-gpu",
                                     "--no-first-run",
                                     "--user-data-dir=" + profile_.path().string(),
                                     "--enable-logging=stderr",
                                     "--v=0",
                                     "--virtual-time-budget=10000",
                                     "--window-size=1200,900"};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back("file://" + fs::absolute(page).string() + hash);
    return runProgram(binary_, args, 180);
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
  static std::vector<std::string> consoleLines(const std::string& log) {
    std::vector<std::string> lines;
    size_t start = 0;
    while (start < log.size()) {
      size_t end = log.find('\n', start);
      if (end == std::string::npos) end = log.size();
      const std::string line = log.substr(start, end - start);
      if (line.find(":CONSOLE") != std::string::npos) lines.push_back(line);
      start = end + 1;
    }
    return lines;
  }
  static std::string attribute(const std::string& dom, const std::string& name) {
    const std::string key = name + "=\"";
    const size_t pos = dom.find(key);
    if (pos == std::string::npos) return "";
    const size_t end = dom.find('"', pos + key.size());
    return dom.substr(pos + key.size(), end - pos - key.size());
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
  std::set<uint32_t> colours;
  const size_t nc = png.channels.size();
  for (size_t i = 0; i + 2 < png.pixels.size(); i += nc)
    colours.insert(uint32_t(png.pixels[i] * 255) << 16 | uint32_t(png.pixels[i + 1] * 255) << 8 |
                   uint32_t(png.pixels[i + 2] * 255));
  EXPECT_GT(colours.size(), 200u);
  for (const auto& line : consoleLines(s.err)) ADD_FAILURE() << "console: " << line;
}

}  // namespace
}  // namespace relief::test

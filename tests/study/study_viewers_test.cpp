// relief study's viewers: each scene variant's runs in compare.html's viewer beside their
// reference (viewers/<scene key>.html), and index.html's thumbnails linking there. End to end
// on a tiny study (two methods at two amplitudes, 64×48, 2 spp): every run has a link, every
// link's page exists, and headless Chromium opens it with the run shown and its reference
// among the layers.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "study/viewers.h"
#include "support/browser.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(StudyViewerLink, PointsAtTheVariantsPageWithTheRunAndReference) {
  EXPECT_EQ(studyViewerLink("amp1", "bump_spp2_amp1"),
            "viewers/amp1.html#a=bump_spp2_amp1&b=reference");
  EXPECT_EQ(studyViewerLink("a b", "x&y=z"), "viewers/a%20b.html#a=x%26y%3Dz&b=reference");
}

class StudyViewers : public testing::Test {
 protected:
  TempDir dir_{"relief-study-viewers"};
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

TEST_F(StudyViewers, ThumbnailsOpenTheRunBesideItsReference) {
  writeSceneFile(dir_ / "ball.json", bumpyBallScene(64, 48, 2, "path", 0.06));
  const std::string study = writeSceneFile(
      dir_ / "tiny.json", {{"name", "tiny"},
                           {"scene", "ball.json"},
                           {"reference", {{"spp", 4}, {"dicing_rate", 1}}},
                           {"axes", {{"method", {"bump", "normal"}}, {"amplitude", {1, 3}}}}});
  const fs::path out = dir_ / "out";
  const ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();

  const CsvTable csv = readCsv(out / "results.csv");
  ASSERT_EQ(csv.rows.size(), 4u);
  const json links = json::parse(readFileBytes(out / "viewers" / "viewers.json"));
  const std::string index = readFileBytes(out / "index.html");
  std::set<std::string> pages;
  for (const auto& row : csv.rows) {
    const std::string key = row.at("key");
    SCOPED_TRACE(key);
    ASSERT_TRUE(links.contains(key));
    const std::string link = links[key];
    const std::string page = link.substr(0, link.find('#'));
    EXPECT_EQ(link.substr(link.find('#')), "#a=" + key + "&b=reference");
    EXPECT_TRUE(fs::exists(out / page)) << page;
    pages.insert(page);
    // The thumbnail opens the viewer (& escaped in the attribute); the name, the full render.
    std::string escaped = link;
    escaped.replace(escaped.find('&'), 1, "&amp;");
    EXPECT_NE(index.find("<a class=\"thumb\" href=\"" + escaped + "\"><img"), std::string::npos);
    EXPECT_NE(index.find("<a href=\"" + row.at("image") + "\">" + key + "</a>"), std::string::npos);
  }
  EXPECT_EQ(pages.size(), 2u) << "one page per amplitude (scene variant)";

  const std::string chromium = findChromium();
  ASSERT_FALSE(chromium.empty()) << noChromiumMessage("the study's viewer pages");
  TempDir profile("relief-chromium");
  const std::string key = csv.rows.back().at("key");
  const std::string link = links[key];
  const ProcessResult dom = runHeadlessChromium(
      chromium, profile, {"--dump-dom", "--window-size=1200,900"},
      fileUrl(out / link.substr(0, link.find('#')), link.substr(link.find('#'))));
  ASSERT_TRUE(dom.exited && dom.exitCode == 0) << dom.describe();
  for (const auto& line : consoleLines(dom.err)) ADD_FAILURE() << "console: " << line;
  EXPECT_EQ(attribute(dom.out, "data-viewer-ready"), "true");
  EXPECT_EQ(attribute(dom.out, "data-viewer-a"), key);
  EXPECT_EQ(attribute(dom.out, "data-viewer-layers"), "3") << "the reference and two runs";
  EXPECT_NE(dom.out.find(">reference (reference)</th>"), std::string::npos);
}

}  // namespace
}  // namespace relief::test

// SIGTERM during a long render: relief stops after the tiles in flight, writes what it has
// as a partial image marked "relief:partial", and exits with status 130 on its own (it is
// not killed by the signal). A user who interrupts a two-hour render keeps the pixels.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "render/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

TEST(CliSignal, SigtermWritesAPartialImageAndExits130) {
  TempDir dir("relief-signal");
  const std::string out = (dir / "partial.exr").string(), stats = (dir / "stats.json").string();
  // Minutes of work in total, but many small tiles (16×16 pixels × 256 spp each), so the
  // render notices the signal within a fraction of a second.
  ReliefProcess relief({"render", sourcePath("scenes/default.json"), "-o", out, "--res", "640x640",
                        "--spp", "256", "--threads", "2", "--quiet", "--stats", stats});
  ASSERT_GT(relief.pid(), 0);
  // Signal only once relief handles SIGTERM (it installs the handler before loading the
  // scene), then give it time to render some tiles: a render stopped before its first pixel
  // writes no image at all, and set-up can take a second on a busy machine.
  ASSERT_TRUE(relief.waitForSignalHandler(SIGTERM, 60))
      << "relief never installed a SIGTERM handler";
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  ASSERT_TRUE(relief.running()) << "the render finished before it could be interrupted";
  ASSERT_TRUE(relief.sendSignal(SIGTERM));
  const ProcessResult r = relief.wait(60);
  ASSERT_FALSE(r.timedOut) << "relief did not stop after SIGTERM: " << r.describe();
  ASSERT_TRUE(r.exited) << "relief was killed by the signal instead of handling it: "
                        << r.describe();
  EXPECT_EQ(r.exitCode, 130) << r.describe();
  EXPECT_NE(r.err.find("partial"), std::string::npos)
      << "stderr should say the image is partial: " << r.describe();

  ASSERT_TRUE(fs::exists(out)) << "no partial image written";
  const Image img = readImage(out);
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 640);
  EXPECT_EQ(img.channels.size(), 14u + kSurfaceChannels.size());
  ASSERT_EQ(img.metadata.count("relief:partial"), 1u)
      << "the partial image must carry relief:partial";
  EXPECT_EQ(img.metadata.at("relief:partial"), "1");
  // Stopped early: some pixels were never rendered (no coverage anywhere in them).
  int unrendered = 0;
  const int a = img.channelIndex("A"), g = img.channelIndex("G");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      unrendered += img.at(x, y, a) == 0.0f && img.at(x, y, g) == 0.0f;
  EXPECT_GT(unrendered, 0);
  // No temporary file left behind next to the output.
  for (const auto& name : dir.fileNames()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;

  std::ifstream in(stats);
  if (in) {
    const nlohmann::json s = nlohmann::json::parse(in);
    if (s.contains("partial")) EXPECT_TRUE(s["partial"].get<bool>());
  }
}

}  // namespace
}  // namespace relief::test

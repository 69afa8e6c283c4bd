// SIGTERM during a long render: relief stops after the tiles in flight, writes what it has
// as a partial image marked "relief:partial", and exits with status 130 on its own (it is
// not killed by the signal). A user who interrupts a two-hour render keeps the pixels.
// SIGINT or SIGTERM during a long set-up phase (dicing, relief bake, relief normalmap) ends
// the command with status 130 within a second or two of the signal, writing no image.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "image/image_io.h"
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

// Starts relief, waits until it handles `sig` and then `delay` more, signals it and waits.
struct Interruption {
  ProcessResult result;
  double secondsToExit = -1;  // from the signal to the exit
  bool stillRunningAtSignal = false;
};
Interruption interrupt(const std::vector<std::string>& args, int sig,
                       std::chrono::milliseconds delay) {
  Interruption i;
  ReliefProcess relief(args);
  if (!relief.waitForSignalHandler(sig, 60)) {
    i.result = relief.wait(1);
    return i;
  }
  std::this_thread::sleep_for(delay);
  i.stillRunningAtSignal = relief.running();
  const auto sent = std::chrono::steady_clock::now();
  relief.sendSignal(sig);
  i.result = relief.wait(120);
  i.secondsToExit = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  return i;
}

// A budget-bound dice: far finer than the budget allows, so dicing fills the budget, coarsens
// the rate and dices again, for seconds (7 s on 2 busy cores) before the first sample.
nlohmann::json slowDicingScene() {
  nlohmann::json scene = bumpyBallScene(640, 480, 1, "path", 0.05);
  scene["render"]["relief"] = "displacement";
  scene["render"]["dicing_rate"] = 0.02;
  scene["render"]["dicing_max_triangles"] = 3000000;
  return scene;
}

// The whole time limit of a prompt stop: a property with a generous bound, not a benchmark
// (polls come every few milliseconds; the rest is exit and a busy machine).
constexpr double kPromptSeconds = 2.0;

void expectPromptStop(const Interruption& i, const std::string& phase) {
  ASSERT_TRUE(i.stillRunningAtSignal) << "finished before the signal: " << i.result.describe();
  ASSERT_FALSE(i.result.timedOut) << i.result.describe();
  ASSERT_TRUE(i.result.exited) << "killed by the signal instead of handling it: "
                               << i.result.describe();
  EXPECT_EQ(i.result.exitCode, 130) << i.result.describe();
  EXPECT_LT(i.secondsToExit, kPromptSeconds) << "the signal waited for the phase to end";
  EXPECT_NE(i.result.err.find("interrupted while " + phase), std::string::npos)
      << "stderr should name the phase: " << i.result.describe();
}

TEST(CliSignal, SigintDuringDicingExits130AtOnceWritingNothing) {
  TempDir dir("relief-signal-dice");
  const std::string scene = writeSceneFile(dir / "scene.json", slowDicingScene());
  const std::string out = (dir / "out.exr").string();
  const Interruption i = interrupt({"render", scene, "-o", out, "--threads", "2", "--quiet"},
                                   SIGINT, std::chrono::milliseconds(1500));
  expectPromptStop(i, "dicing");
  EXPECT_FALSE(fs::exists(out)) << "a set-up interrupt has no pixels to write";
  for (const auto& name : dir.fileNames()) EXPECT_EQ(name.find(".lock"), std::string::npos) << name;
}

TEST(CliSignal, SigtermDuringDicingExits130AtOnce) {
  TempDir dir("relief-signal-dice");
  const std::string scene = writeSceneFile(dir / "scene.json", slowDicingScene());
  const std::string out = (dir / "out.png").string();
  const Interruption i = interrupt({"render", scene, "-o", out, "--threads", "2", "--quiet"},
                                   SIGTERM, std::chrono::milliseconds(1500));
  expectPromptStop(i, "dicing");
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliSignal, SigintDuringCompareDicingExits130AtOnce) {
  // relief compare renders without partial images: a stop in dicing ends it the same way.
  TempDir dir("relief-signal-compare");
  const std::string scene = writeSceneFile(dir / "scene.json", slowDicingScene());
  const Interruption i = interrupt({"compare", scene, "-o", (dir / "cmp").string(), "--methods",
                                    "displacement", "--threads", "2", "--quiet"},
                                   SIGINT, std::chrono::milliseconds(1500));
  expectPromptStop(i, "dicing");
}

TEST(CliSignal, SigtermDuringBakeExits130AtOnceWritingNothing) {
  TempDir dir("relief-signal-bake");
  const std::string out = (dir / "normal.png").string();
  // Minutes of rays: 2048² texels, 16 samples and 32 occlusion rays each.
  const Interruption i = interrupt(
      {"bake", "--low", sourcePath("scenes/bake/low.gltf"), "--high",
       sourcePath("scenes/bake/high.gltf"), "-o", out, "--size", "2048", "--samples", "16",
       "--ao-samples", "32", "--ao-map", (dir / "ao.png").string(), "--threads", "2", "--quiet"},
      SIGTERM, std::chrono::milliseconds(1500));
  expectPromptStop(i, "baking");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "ao.png"));
}

TEST(CliSignal, SigintDuringNormalmapExits130AtOnceWritingNothing) {
  TempDir dir("relief-signal-normalmap");
  // A big height image (4096² floats, noise so it compresses badly): reading and converting
  // it takes seconds; the signal comes as soon as relief handles it.
  const int size = 4096;
  Image height;
  height.width = height.height = size;
  height.channels = {"Y"};
  height.pixels.resize(size_t(size) * size);
  uint32_t state = 12345;
  for (float& v : height.pixels) {
    state = state * 1664525u + 1013904223u;
    v = float(state >> 8) / float(1u << 24);
  }
  const std::string input = (dir / "height.exr").string();
  writeImage(height, input);
  height = Image();
  const std::string out = (dir / "normal.png").string();
  const Interruption i = interrupt({"normalmap", input, "-o", out, "--bits", "16"}, SIGINT,
                                   std::chrono::milliseconds(0));
  expectPromptStop(i, "reading the height image");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace relief::test

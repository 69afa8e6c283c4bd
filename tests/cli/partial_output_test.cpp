// An interrupted render never replaces a complete output: its partial image goes to
// NAME.partial.EXT beside NAME.EXT (its --stats to STATS.partial.json), unless NAME.EXT is
// itself a partial of the same render, which it then replaces. A render interrupted before
// any pixel was rendered (in set-up) writes nothing at all.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <chrono>
#include <thread>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

// A scene with next to no set-up (no relief), so sampling starts at once.
std::string quickScene(const fs::path& dir) {
  return writeSceneFile(dir / "scene.json", bumpyBallScene(640, 640, 256, "path", 0.0));
}

// Minutes of sampling in many small tiles, so a signal is noticed within a fraction of a second.
std::vector<std::string> longRender(const fs::path& out) {
  return {"render", quickScene(out.parent_path()), "-o", out.string(), "--threads", "2", "--quiet"};
}

// A complete image at `out` (a quick render of the same scene).
void renderComplete(const fs::path& out) {
  const ProcessResult r = runRelief({"render", quickScene(out.parent_path()), "-o", out.string(),
                                     "--res", "32x32", "--spp", "1", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
}

// Runs `args`, interrupts it with SIGINT `afterMs` after its handler is in place (0 = at once,
// in set-up), returns what it did.
ProcessResult interruptOnce(const std::vector<std::string>& args, int afterMs) {
  ReliefProcess relief(args);
  EXPECT_TRUE(relief.waitForSignalHandler(SIGINT, 60)) << "no SIGINT handler";
  std::this_thread::sleep_for(std::chrono::milliseconds(afterMs));
  EXPECT_TRUE(relief.running()) << "the render ended before it could be interrupted";
  relief.sendSignal(SIGINT);
  return relief.wait(120);
}

// The same once sampling is under way: on a busy machine set-up can outlast the first wait,
// and a render stopped before its first pixel writes nothing, so wait longer and run again.
ProcessResult interrupt(const std::vector<std::string>& args, int afterMs) {
  ProcessResult r;
  for (int attempt = 0; attempt < 3; ++attempt, afterMs *= 3) {
    r = interruptOnce(args, afterMs);
    if (r.err.find("before any pixel") == std::string::npos) break;
  }
  return r;
}

bool isPartial(const fs::path& file) {
  const Image header = readImageHeader(file.string());
  const auto it = header.metadata.find("relief:partial");
  return it != header.metadata.end() && it->second == "1";
}

// A file written and renamed into place is a new inode.
ino_t inode(const fs::path& file) {
  struct stat st {};
  EXPECT_EQ(stat(file.c_str(), &st), 0) << file;
  return st.st_ino;
}

void expectNoTemporaries(const TempDir& dir) {
  for (const auto& name : dir.fileNames()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
}

TEST(PartialOutput, AnInterruptedRenderWritesBesideACompleteImage) {
  TempDir dir("relief-partial");
  const fs::path out = dir / "out.exr", stats = dir / "stats.json";
  renderComplete(out);
  writeTextFile(stats, "{\"complete\": true}\n");
  const std::string complete = readFileBytes(out);
  std::vector<std::string> args = longRender(out);
  args.insert(args.end(), {"--stats", stats.string()});
  const ProcessResult r = interrupt(args, 2000);
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 130) << r.describe();
  EXPECT_TRUE(readFileBytes(out) == complete) << "the complete image was replaced by a partial";
  EXPECT_TRUE(readFileBytes(stats) == "{\"complete\": true}\n");
  const fs::path partial = dir / "out.partial.exr";
  ASSERT_TRUE(fs::exists(partial)) << r.describe();
  EXPECT_TRUE(isPartial(partial));
  EXPECT_EQ(readImageHeader(partial.string()).width, 640);
  EXPECT_TRUE(fs::exists(dir / "stats.partial.json"));
  EXPECT_NE(r.err.find("out.partial.exr"), std::string::npos) << r.describe();
  expectNoTemporaries(dir);
}

TEST(PartialOutput, AnInterruptedRenderReplacesItsOwnEarlierPartial) {
  TempDir dir("relief-partial");
  const fs::path out = dir / "out.exr";
  ProcessResult r = interrupt(longRender(out), 2000);
  ASSERT_TRUE(r.exited && r.exitCode == 130) << r.describe();
  ASSERT_TRUE(fs::exists(out)) << "nothing was there: the partial goes to the output itself";
  ASSERT_TRUE(isPartial(out));
  const ino_t first = inode(out);
  r = interrupt(longRender(out), 2000);
  ASSERT_TRUE(r.exited && r.exitCode == 130) << r.describe();
  EXPECT_TRUE(isPartial(out));
  EXPECT_NE(inode(out), first) << "the earlier partial of this render should be replaced";
  EXPECT_FALSE(fs::exists(dir / "out.partial.exr"));
  expectNoTemporaries(dir);
}

TEST(PartialOutput, AnotherRendersPartialIsKeptToo) {
  TempDir dir("relief-partial");
  const fs::path out = dir / "out.exr";
  ProcessResult r = interrupt(longRender(out), 2000);
  ASSERT_TRUE(r.exited && r.exitCode == 130) << r.describe();
  const std::string first = readFileBytes(out);
  std::vector<std::string> other = longRender(out);
  other.insert(other.end(), {"--seed", "7"});  // another render: another fingerprint
  r = interrupt(other, 2000);
  ASSERT_TRUE(r.exited && r.exitCode == 130) << r.describe();
  EXPECT_TRUE(readFileBytes(out) == first);
  EXPECT_TRUE(fs::exists(dir / "out.partial.exr"));
}

TEST(PartialOutput, AnInterruptInSetUpWritesNothing) {
  TempDir dir("relief-partial");
  const fs::path out = dir / "out.exr";
  renderComplete(out);
  const std::string complete = readFileBytes(out);
  // Displacement diced finely: seconds of set-up before the first tile.
  const std::string scene =
      writeSceneFile(dir / "ball.json", bumpyBallScene(640, 480, 64, "path", 0.06));
  const ProcessResult r = interruptOnce(
      {"render", scene, "-o", out.string(), "--relief", "displacement", "--dicing-rate", "0.5",
       "--threads", "2", "--quiet", "--stats", (dir / "stats.json").string()},
      0);
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 130) << r.describe();
  EXPECT_TRUE(readFileBytes(out) == complete);
  EXPECT_FALSE(fs::exists(dir / "out.partial.exr")) << "an all-black image is no partial";
  EXPECT_FALSE(fs::exists(dir / "stats.json"));
  EXPECT_NE(r.err.find("interrupted"), std::string::npos) << r.describe();
  expectNoTemporaries(dir);
}

}  // namespace
}  // namespace relief::test

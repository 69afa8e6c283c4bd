// A full disk must not cost the user a good file: every writer checks each write, the fsync
// and the close, and renames only a complete file over the output. Here the disk is "full"
// because relief runs under a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored: write() fails
// with EFBIG past the limit). Each writer kind must then exit 1 with a message naming the
// output, leave the old file's bytes as they were and leave no temporary file behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const char kOld[] = "an earlier, complete output that a full disk must not destroy\n";

// Under the limit: what relief prints (a line or two) fits; the outputs below do not.
constexpr long long kLimit = 1500;

// Names of the regular files in `dir`, sorted.
std::vector<std::string> fileNamesIn(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

json smallScene(int width, int height) {
  return bumpyBallScene(width, height, 1, "path", 0.0);
}

// Runs relief on a full disk with `output` already holding kOld; checks the promise.
void expectOldFileKept(const TempDir& dir, const std::vector<std::string>& args,
                       const fs::path& output, long long limit = kLimit) {
  writeTextFile(output, kOld);
  const std::vector<std::string> before = dir.fileNames();
  const ProcessResult r = runReliefWithFileSizeLimit(args, limit, 120);
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 1) << "a failed write is not success (nor bad input): " << r.describe();
  EXPECT_NE(r.err.find(output.filename().string()), std::string::npos)
      << "the message should name the output: " << r.describe();
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.describe();
  EXPECT_TRUE(readFileBytes(output) == kOld) << output << " was damaged";
  EXPECT_EQ(dir.fileNames(), before) << "a temporary file was left behind (or one removed)";
}

TEST(FullDisk, PngRenderKeepsTheOldFile) {
  TempDir dir("relief-full-disk");
  const std::string scene = writeSceneFile(dir / "scene.json", smallScene(96, 64));
  expectOldFileKept(dir, {"render", scene, "-o", (dir / "out.png").string(), "--quiet"},
                    dir / "out.png");
}

TEST(FullDisk, JpegRenderKeepsTheOldFileAndLeavesNoTemporary) {
  TempDir dir("relief-full-disk");
  const std::string scene = writeSceneFile(dir / "scene.json", smallScene(128, 96));
  expectOldFileKept(dir, {"render", scene, "-o", (dir / "out.jpg").string(), "--quiet"},
                    dir / "out.jpg");
}

TEST(FullDisk, ExrRenderKeepsTheOldFile) {
  TempDir dir("relief-full-disk");
  const std::string scene = writeSceneFile(dir / "scene.json", smallScene(32, 24));
  expectOldFileKept(dir, {"render", scene, "-o", (dir / "out.exr").string(), "--quiet"},
                    dir / "out.exr");
}

TEST(FullDisk, StatsJsonKeepsTheOldFile) {
  TempDir dir("relief-full-disk");
  // A 1×1 PNG (~500 bytes) fits under the limit; a displacement render's statistics (~950
  // bytes of JSON) do not.
  const long long limit = 700;
  const std::string scene =
      writeSceneFile(dir / "scene.json", bumpyBallScene(1, 1, 1, "path", 0.06));
  const fs::path image = dir / "out.png";
  const ProcessResult fits = runReliefWithFileSizeLimit(
      {"render", scene, "-o", image.string(), "--relief", "displacement", "--quiet"}, limit, 120);
  ASSERT_TRUE(fits.exited && fits.exitCode == 0)
      << "the image alone should fit: " << fits.describe();
  expectOldFileKept(dir,
                    {"render", scene, "-o", image.string(), "--relief", "displacement", "--quiet",
                     "--stats", (dir / "stats.json").string()},
                    dir / "stats.json", limit);
}

TEST(FullDisk, NormalmapKeepsTheOldFile) {
  TempDir dir("relief-full-disk");
  Image height;
  height.width = height.height = 64;
  height.channels = {"R", "G", "B"};
  height.pixels.resize(64 * 64 * 3);
  for (size_t i = 0; i < height.pixels.size(); ++i)
    height.pixels[i] = float((i / 3 * 7919) % 97) / 96;  // noise: a PNG that compresses badly
  writeImage(height, (dir / "height.png").string());
  expectOldFileKept(dir,
                    {"normalmap", (dir / "height.png").string(), "-o",
                     (dir / "normal.png").string(), "--bits", "16"},
                    dir / "normal.png");
}

// A text writer of the studies: `relief study --merge` writes results.csv from the shards.
TEST(FullDisk, StudyMergeKeepsTheOldResults) {
  TempDir dir("relief-full-disk");
  const std::string oldCache = std::getenv("XDG_CACHE_HOME") ? std::getenv("XDG_CACHE_HOME") : "";
  setenv("XDG_CACHE_HOME", (dir / "cache").c_str(), 1);
  writeSceneFile(dir / "ball.json", bumpyBallScene(32, 24, 1, "path", 0.06));
  const std::string study =
      writeSceneFile(dir / "study.json", {{"name", "full-disk"},
                                          {"scene", "ball.json"},
                                          {"reference", {{"spp", 1}, {"dicing_rate", 2}}},
                                          {"axes", {{"method", {"bump", "normal", "parallax"}}}}});
  const fs::path out = dir / "out";
  ProcessResult r = runRelief(
      {"study", study, "-o", out.string(), "--quiet", "--no-charts", "--shard", "0/1"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  // What the merge would write is bigger than the limit: three rows of ~40 columns.
  writeTextFile(out / "results.csv", kOld);
  const std::vector<std::string> before = fileNamesIn(out);
  r = runReliefWithFileSizeLimit({"study", "--merge", out.string(), "--no-charts", "--quiet"}, 600,
                                 120);
  EXPECT_TRUE(r.exited && r.exitCode == 1) << r.describe();
  EXPECT_NE(r.err.find("results.csv"), std::string::npos) << r.describe();
  EXPECT_TRUE(readFileBytes(out / "results.csv") == kOld);
  EXPECT_EQ(fileNamesIn(out), before) << "a temporary file was left behind";
  if (oldCache.empty())
    unsetenv("XDG_CACHE_HOME");
  else
    setenv("XDG_CACHE_HOME", oldCache.c_str(), 1);
}

}  // namespace
}  // namespace relief::test

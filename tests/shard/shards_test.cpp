// Shards (shard/shards.h) and the Slurm job of a tiled render (shard/tiled_render.h) called
// directly: "I/N" parsing and ownership, the done markers a resubmission and a merge read,
// shell quoting, and the command lines a tiled render submits.
#include "shard/shards.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "shard/tiled_render.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

TEST(Shards, ParseOwnAndTag) {
  const Shard s = parseShard("1/4");
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 4);
  EXPECT_TRUE(s.active());
  EXPECT_EQ(s.tag(), "1-of-4");
  EXPECT_TRUE(s.owns(1));
  EXPECT_TRUE(s.owns(5));
  EXPECT_FALSE(s.owns(4));
  EXPECT_FALSE(Shard{}.active());
  for (const char* bad : {"4/4", "1/0", "-1/2", "x", "1/2/3", ""})
    EXPECT_NE(inputErrorOf([&] { parseShard(bad, "--tile"); }).find("--tile: expected I/N"),
              std::string::npos)
        << bad;
}

TEST(Shards, DoneMarkersTellWhatIsLeft) {
  TempDir dir("relief-shards");
  const std::string d = dir.path().string();
  EXPECT_EQ(missingShards(d, 3), (std::vector<int>{0, 1, 2}));
  markShardDone(d, Shard{1, 3, true});
  EXPECT_EQ(missingShards(d, 3), (std::vector<int>{0, 2}));
  EXPECT_NE(inputErrorOf([&] { requireShardsDone(d, 3); }).find("shards not finished: 0, 2 of 3"),
            std::string::npos);
  EXPECT_EQ(shardCountIn(d, "relief study"), 3);
  EXPECT_NO_THROW(checkNoOtherSplit(d, 3));
  EXPECT_NE(inputErrorOf([&] { checkNoOtherSplit(d, 4); }).find("a split into 3, not 4"),
            std::string::npos);
  markShardDone(d, Shard{0, 3, true});
  markShardDone(d, Shard{2, 3, true});
  EXPECT_NO_THROW(requireShardsDone(d, 3));
  EXPECT_EQ(shardList({0, 2, 5}), "0, 2, 5");
}

TEST(Shards, ShellQuotingKeepsEveryWordOneWord) {
  EXPECT_EQ(shellQuote("plain/path-1.exr"), "plain/path-1.exr");
  EXPECT_EQ(shellQuote("two words"), "'two words'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote(""), "''");
}

TEST(TiledRender, TheJobRendersEachBandAndMergesThemAll) {
  TempDir dir("relief-tiled");
  RenderJobOptions render;
  render.scene.scene = sourcePath("scenes/default.json");
  render.scene.res = "32x24";
  render.output = (dir / "big.exr").string();
  const SlurmJob job = tiledRenderJob(render, 3);
  const std::string parts = (dir / "big.exr").string() + ".parts";
  EXPECT_EQ(job.dir, parts);
  EXPECT_EQ(job.count, 3);
  const auto& shard = job.shardCommand;
  auto after = [](const std::vector<std::string>& argv, const std::string& flag) {
    const auto it = std::find(argv.begin(), argv.end(), flag);
    return it == argv.end() || it + 1 == argv.end() ? std::string("(absent)") : *(it + 1);
  };
  EXPECT_EQ(shard[1], "render");
  EXPECT_EQ(shard[2], sourcePath("scenes/default.json"));
  EXPECT_EQ(after(shard, "--res"), "32x24");
  EXPECT_EQ(after(shard, "-o"), parts + "/part-{I}.exr");
  EXPECT_EQ(after(shard, "--tile"), "{I}/3");
  EXPECT_EQ(after(shard, "--threads"), "{CPUS}");  // the cores Slurm gives the task
  const auto& merge = job.mergeCommand;
  EXPECT_EQ(merge[1], "merge");
  EXPECT_EQ(merge[2], parts + "/part-0.exr");
  EXPECT_EQ(merge[4], parts + "/part-2.exr");
  EXPECT_EQ(after(merge, "-o"), (dir / "big.exr").string());
}

TEST(TiledRender, BadRequestsFailBeforeAnythingIsSubmitted) {
  TempDir dir("relief-tiled");
  RenderJobOptions render;
  render.scene.scene = sourcePath("scenes/default.json");
  render.scene.res = "32x24";
  render.output = (dir / "big.exr").string();
  TiledRenderOptions tiled;
  tiled.slurm.enabled = true;
  tiled.tiles = 0;
  EXPECT_NE(
      inputErrorOf([&] { submitTiledRender(render, tiled); }).find("--tiles must be at least 1"),
      std::string::npos);
  tiled.tiles = 25;  // 24 rows
  EXPECT_NE(inputErrorOf([&] { submitTiledRender(render, tiled); }).find("more bands than"),
            std::string::npos);
  tiled.tiles = 2;
  render.crop = "0,0,4,4";
  EXPECT_NE(
      inputErrorOf([&] { submitTiledRender(render, tiled); }).find("--slurm splits the image"),
      std::string::npos);
  render.crop.clear();
  render.output = (dir / "big.png").string();
  EXPECT_NE(inputErrorOf([&] { submitTiledRender(render, tiled); }).find("written as .exr"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "big.png.parts"));
}

}  // namespace
}  // namespace relief::test

// The bake job (bake/bake_job.h) called directly: the options it resolves, the maps and stats
// it writes for the shipped example, and the outputs it refuses before baking.
#include "bake/bake_job.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

BakeJobOptions shippedExample(const TempDir& dir) {
  BakeJobOptions options;
  options.low = sourcePath("scenes/bake/low.gltf");
  options.high = sourcePath("scenes/bake/high.gltf");
  options.output = (dir / "normal.png").string();
  options.size = 32;
  options.bake.quiet = true;
  return options;
}

TEST(BakeJob, ResolvesSizeSpaceCageHitSeedAndAoSamples) {
  TempDir dir("relief-bake-job");
  BakeJobOptions options = shippedExample(dir);
  options.space = "object";
  options.cageHit = "outside";
  options.seed = 7;
  options.bake.aoSamples = 5;  // no AO map: none cast
  BakeOptions o = resolvedBakeOptions(options);
  EXPECT_EQ(o.width, 32);
  EXPECT_EQ(o.height, 32);
  EXPECT_EQ(o.space, BakeOptions::Space::Object);
  EXPECT_EQ(o.cageHit, BakeOptions::CageHit::Outside);
  EXPECT_EQ(o.seed, 7u);
  EXPECT_EQ(o.aoSamples, 0);
  options.aoMap = (dir / "ao.png").string();
  EXPECT_EQ(resolvedBakeOptions(options).aoSamples, 5);
  options.bake.aoSamples = 0;
  EXPECT_EQ(resolvedBakeOptions(options).aoSamples, 32);  // the default with an AO map
  options.bake.aoSamples = -1;
  EXPECT_THROW(resolvedBakeOptions(options), InputError);
}

TEST(BakeJob, WritesTheMapsAndStatsOfTheShippedExample) {
  TempDir dir("relief-bake-job");
  BakeJobOptions options = shippedExample(dir);
  options.heightMap = (dir / "height.exr").string();
  options.missMask = (dir / "mask.png").string();
  options.statsPath = (dir / "bake.json").string();
  const BakeResult r = bakeToFiles(options);
  EXPECT_GT(r.coveredTexels, 0u);
  const Image normals = readImage(options.output);
  EXPECT_EQ(normals.width, 32);
  EXPECT_EQ(normals.channels.size(), 3u);
  const Image height = readImage(options.heightMap);
  EXPECT_EQ(height.channels.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(options.missMask));
  const nlohmann::json stats = nlohmann::json::parse(readFileBytes(options.statsPath));
  EXPECT_EQ(stats["size"], 32);
  EXPECT_EQ(stats["covered_texels"], r.coveredTexels);
  EXPECT_EQ(stats["ao_samples"], 0);
  EXPECT_EQ(stats["space"], "tangent");
}

TEST(BakeJob, RefusesOutputsThatCollideBeforeBaking) {
  TempDir dir("relief-bake-job");
  BakeJobOptions options = shippedExample(dir);
  options.heightMap = options.output;
  try {
    bakeToFiles(options);
    ADD_FAILURE() << "two outputs onto one file were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("both -o and --height-map"), std::string::npos)
        << e.what();
  }
  options.heightMap.clear();
  options.output = options.high;  // over an input
  EXPECT_THROW(bakeToFiles(options), InputError);
  options = shippedExample(dir);
  options.output = (dir / "normal.bmp").string();
  options.low = (dir / "missing.gltf").string();  // never read: the format is checked first
  try {
    bakeToFiles(options);
    ADD_FAILURE() << "a .bmp output was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown image format"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(dir.fileNames().empty());
}

}  // namespace
}  // namespace relief::test

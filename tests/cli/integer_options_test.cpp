// Integers on the command line are parsed whole into 64 bits and range-checked, never
// wrapped: `--res 4294967328x24` rendered 32 wide before, `--shard 4294967296/4294967297`
// was shard 0 of 1. Each exits 2 with the value as given.
#include <gtest/gtest.h>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class IntegerOptions : public ::testing::Test {
 protected:
  void SetUp() override {
    const json scene = {{"render", {{"width", 8}, {"height", 8}, {"spp", 1}}},
                        {"camera", {{"position", {0, 2, 4}}, {"look_at", {0, 0, 0}}}},
                        {"lights", json::array({{{"type", "point"}, {"position", {0, 3, 0}}}})},
                        {"objects", json::array({{{"type", "plane"}, {"size", 4}}})}};
    scene_ = writeSceneFile(dir_ / "scene.json", scene);
  }
  ProcessResult render(std::vector<std::string> extra) {
    std::vector<std::string> args = {"render", scene_, "-o", (dir_ / "out.exr").string(),
                                     "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args);
  }
  void expectRefused(const ProcessResult& r, const std::string& expected) {
    ASSERT_TRUE(r.exited) << r.describe();
    EXPECT_EQ(r.exitCode, 2) << r.describe();
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out.exr"));
  }
  TempDir dir_{"relief-integer-options"};
  std::string scene_;
};

TEST_F(IntegerOptions, ResolutionBeyond32BitsIsRefusedAsGiven) {
  expectRefused(render({"--res", "4294967328x24"}), "4294967328x24");
  expectRefused(render({"--res", "24x4294967304"}), "24x4294967304");
  expectRefused(render({"--res", "99999999999999999999x24"}), "99999999999999999999x24");
  expectRefused(render({"--res", "-8x8"}), "-8x8");
  expectRefused(render({"--res", "8x8 "}), "8x8 ");
  EXPECT_EQ(render({"--res", "12x10"}).exitCode, 0);
}

TEST_F(IntegerOptions, CountsBeyond32BitsAreRefused) {
  expectRefused(render({"--spp", "4294967298"}), "--spp");
  expectRefused(render({"--max-depth", "4294967297"}), "--max-depth");
  expectRefused(render({"--threads", "4294967298"}), "--threads");
  expectRefused(render({"--seed", "4294967296"}), "--seed");
  expectRefused(render({"--seed", "18446744073709551617"}), "--seed");
  expectRefused(render({"--tile", "4294967296/4294967297"}), "4294967296/4294967297");
}

TEST_F(IntegerOptions, ShardsBeyond32BitsAreRefused) {
  const json study = {{"scene", "scene.json"}, {"axes", {{"method", {"none"}}}}};
  writeTextFile(dir_ / "study.json", study.dump());
  const ProcessResult r = runRelief({"study", (dir_ / "study.json").string(), "-o",
                                     (dir_ / "s").string(), "--shard", "4294967296/4294967297"});
  expectRefused(r, "4294967296/4294967297");
}

}  // namespace
}  // namespace relief::test

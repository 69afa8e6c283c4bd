// A scene request (scene/scene_request.h): the command-line overrides it checks, and the
// arguments it gives batch jobs, which parse back into the same request.
#include "scene/scene_request.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"

namespace relief {
namespace {

TEST(SceneRequest, OverridesOnlyWhatWasGiven) {
  SceneRequest r;
  SceneOverrides o = r.overrides();
  EXPECT_FALSE(o.spp || o.seed || o.width || o.relief || o.dicingRate || o.integrator);
  r.spp = 3;
  r.seed = 4294967295LL;
  r.res = "64X48";
  r.relief = "pom";
  r.dicingRate = 0.5f;
  r.integrator = "whitted";
  o = r.overrides();
  EXPECT_EQ(*o.spp, 3);
  EXPECT_EQ(*o.seed, 4294967295u);
  EXPECT_EQ(*o.width, 64);
  EXPECT_EQ(*o.height, 48);
  EXPECT_EQ(*o.relief, ReliefMethod::Pom);
  EXPECT_EQ(*o.dicingRate, 0.5f);
  EXPECT_EQ(*o.integrator, "whitted");
}

TEST(SceneRequest, RefusesMalformedOverrides) {
  auto refused = [](SceneRequest r) {
    try {
      r.overrides();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  SceneRequest r;
  r.spp = 0;
  EXPECT_EQ(refused(r), "--spp must be at least 1, got 0");
  r = {};
  r.seed = -1;
  EXPECT_EQ(refused(r), "--seed must be in 0..4294967295");
  r = {};
  r.res = "64";
  EXPECT_EQ(refused(r), "--res: expected WxH (e.g. 640x480), got '64'");
  r.res = "3000000000x2";
  EXPECT_EQ(refused(r), "--res 3000000000x2 is out of range (1..16384 per side)");
  r = {};
  r.threads = -2;
  EXPECT_EQ(refused(r), "--threads must be >= 0");
  r = {};
  r.relief = "wobbly";
  EXPECT_NE(refused(r), "(accepted)");
}

TEST(SceneRequest, ArgumentsNameTheSceneAbsolutelyAndOnlyWhatWasGiven) {
  SceneRequest r;
  EXPECT_TRUE(r.toArgs().empty());
  r.scene = "scenes/a.json";
  r.spp = 8;
  r.dicingRate = 0.1f;
  r.searchPaths = {"maps"};
  const std::vector<std::string> args = r.toArgs();
  const std::vector<std::string> expected = {std::filesystem::absolute("scenes/a.json").string(),
                                             "--spp",
                                             "8",
                                             "--dicing-rate",
                                             "0.100000001",  // every digit of the float
                                             "--search-path",
                                             std::filesystem::absolute("maps").string()};
  EXPECT_EQ(args, expected);
}

}  // namespace
}  // namespace relief

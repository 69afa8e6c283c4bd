// The process-wide stop flag (core/stop.h), through scene loading and the Renderer: set-up
// (normal-map baking, dicing) throws Interrupted naming the phase; sampling with a cancel flag
// returns the tiles done as a partial image, and without one throws Interrupted.
#include "core/stop.h"

#include <gtest/gtest.h>

#include "render/renderer.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using nlohmann::json;
using test::TempDir;

class RendererStop : public ::testing::Test {
 protected:
  void TearDown() override { clearStopRequest(); }
  Scene load(const std::string& relief) {
    json j = test::bumpyBallScene(32, 24, 1, "path", 0.05);
    j["render"]["relief"] = relief;
    return loadSceneJson(j, (dir_ / "scene.json").string(), dir_.path().string(), {});
  }
  // What Renderer's constructor threw with a stop requested ("" when it did not throw).
  std::string setUpInterruption(const Scene& scene) {
    requestStop();
    RenderOptions options;
    options.quiet = true;
    try {
      Renderer renderer(scene, options);
    } catch (const Interrupted& e) {
      clearStopRequest();
      return e.what();
    }
    clearStopRequest();
    return "";
  }
  TempDir dir_{"relief-renderer-stop"};
  test::ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

TEST_F(RendererStop, DicingStopsWithInterrupted) {
  EXPECT_EQ(setUpInterruption(load("displacement")), "interrupted while dicing");
}

TEST_F(RendererStop, NormalMapBakingStopsWithInterrupted) {
  // The scene loader bakes the map (against the mesh it shades).
  requestStop();
  try {
    load("normal");
    ADD_FAILURE() << "the bake ignored the stop request";
  } catch (const Interrupted& e) {
    EXPECT_STREQ(e.what(), "interrupted while baking a normal map");
  }
  clearStopRequest();
  EXPECT_EQ(setUpInterruption(load("normal")), "interrupted while setting up the scene")
      << "baked and cached by now";
}

TEST_F(RendererStop, SamplingStopsWithAPartialImageOrInterrupted) {
  const Scene scene = load("bump");
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(scene, options);
  options.cancel = &stopFlag();
  Renderer keeping(scene, options);
  requestStop();
  EXPECT_THROW(renderer.render(nullptr), Interrupted) << "no cancel flag: nothing to keep";
  RenderStats stats;
  const Image partial = keeping.render(&stats);
  EXPECT_TRUE(stats.partial);
  EXPECT_EQ(partial.metadata.at("relief:partial"), "1");
  clearStopRequest();
  const Image whole = keeping.render(&stats);
  EXPECT_FALSE(stats.partial);
  EXPECT_EQ(whole.metadata.count("relief:partial"), 0u);
}

}  // namespace
}  // namespace relief

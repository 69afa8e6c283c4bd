// The ray recording behind `relief bench`'s embree_share: a render records exactly the rays its
// integrator counts (camera, shadow and bounce; not the untimed centre rays of the surface
// channels), recording changes nothing in the image, and the replay traces them all.
#include <gtest/gtest.h>

#include "render/renderer.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using nlohmann::json;
using test::TempDir;

json sphereOnPlane(const char* integrator) {
  return {
      {"render",
       {{"width", 48}, {"height", 32}, {"spp", 4}, {"integrator", integrator}, {"max_depth", 4}}},
      {"camera", {{"position", {0, 1, 3}}, {"look_at", {0, 0.4, 0}}, {"fov", 45}}},
      {"materials",
       {{"floor", {{"type", "diffuse"}, {"color", 0.5}}},
        {"ball", {{"type", "plastic"}, {"color", 0.4}, {"roughness", 0.3}}}}},
      {"lights",
       {{{"type", "directional"}, {"direction", {-0.5, -0.7, -0.3}}, {"irradiance", 3}},
        {{"type", "environment"}, {"radiance", 0.2}}}},
      {"objects",
       {{{"type", "plane"}, {"size", {4, 4}}, {"material", "floor"}},
        {{"type", "sphere"}, {"radius", 0.4}, {"position", {0, 0.4, 0}}, {"material", "ball"}}}}};
}

TEST(RayRecording, RecordsExactlyTheRaysTheIntegratorCounts) {
  for (const char* integrator : {"whitted", "path"}) {
    TempDir dir("relief-recording");
    Scene scene = loadSceneJson(sphereOnPlane(integrator), (dir / "scene.json").string(),
                                dir.path().string(), SceneOverrides{});
    RenderOptions options;
    options.quiet = true;
    Renderer renderer(scene, options);
    RenderStats plain;
    const Image before = renderer.render(&plain);

    RayRecording recording;
    renderer.setRayRecording(&recording);
    RenderStats recorded;
    const Image during = renderer.render(&recorded);
    renderer.setRayRecording(nullptr);

    const auto queries = recording.all();
    EXPECT_EQ(queries.size(), recorded.rays.total()) << integrator;
    EXPECT_GT(recorded.rays.shadow, 0u) << integrator;
    size_t shadow = 0;
    for (const auto& q : queries) shadow += q.occlusion;
    EXPECT_EQ(shadow, recorded.rays.shadow) << integrator;
    // Recording is invisible to the render.
    ASSERT_EQ(before.pixels.size(), during.pixels.size());
    EXPECT_EQ(before.pixels, during.pixels) << integrator;
    EXPECT_GT(renderer.replaySeconds(recording), 0.0);
  }
}

}  // namespace
}  // namespace relief

// A stop request (Ctrl-C, SIGTERM: core/stop.h) cancels Embree's BVH build: the constructor
// throws Interrupted and frees the device; with the request cleared the same build succeeds.
#include "core/stop.h"

#include <gtest/gtest.h>

#include "accel/embree_accel.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using nlohmann::json;
using test::TempDir;

struct ClearStop {
  ~ClearStop() { clearStopRequest(); }
};

TEST(AccelStop, AStopRequestCancelsTheBuild) {
  TempDir dir("relief-accel-stop");
  const Scene scene = loadSceneJson(test::bumpyBallScene(32, 24, 1, "path", 0),
                                    (dir / "scene.json").string(), dir.path().string(), {});
  const SceneGeometry geometry(scene, makeCamera(scene));
  {
    ClearStop clear;
    requestStop();
    try {
      EmbreeAccel accel(geometry);
      ADD_FAILURE() << "the build ignored the stop request";
    } catch (const Interrupted& e) {
      EXPECT_STREQ(e.what(), "interrupted while building the BVH");
    }
  }
  EmbreeAccel accel(geometry);
  Hit hit;
  Ray ray;
  ray.o = glm::vec3(0, 0.5, 3);
  ray.d = glm::vec3(0, 0, -1);
  EXPECT_TRUE(accel.intersect(ray, &hit)) << "the ball is there after an uninterrupted build";
}

}  // namespace
}  // namespace relief

// UV seams must not crack: a glTF cube whose six faces are six UV islands of different texel
// density (the same world edge is 0.5 long in UV on one side of a seam and 0.1 on the other)
// is displaced and seen from inside, against a bright environment. The cube is closed and
// black, so every lit pixel is a camera ray that escaped through a crack; and the diced mesh,
// welded by position, must be a closed 2-manifold.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "render/renderer.h"
#include "support/cli_helpers.h"
#include "support/mesh_checks.h"

namespace relief::test {
namespace {

using nlohmann::json;

// Face f's island: a square of side kIsland[f] at its own place in [0, 1]².
constexpr float kIsland[6] = {0.5f, 0.1f, 0.3f, 0.15f, 0.4f, 0.2f};
constexpr float kOrigin[6][2] = {{0.0f, 0.0f}, {0.55f, 0.0f}, {0.0f, 0.55f},
                                 {0.55f, 0.2f}, {0.55f, 0.4f}, {0.35f, 0.55f}};

GltfMeshData islandCube() {
  GltfMeshData cube = cubeMesh(0.5f);
  const glm::vec2 corner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int f = 0; f < 6; ++f)
    for (int c = 0; c < 4; ++c)
      cube.uvs.push_back(glm::vec2(kOrigin[f][0], kOrigin[f][1]) + kIsland[f] * corner[c]);
  return cube;
}

// The camera sits at the cube's centre looking into a corner, so three seams and the faces
// around them fill the frame.
json insideCubeScene(const std::string& method) {
  return json{
      {"render",
       {{"width", 96},
        {"height", 96},
        {"spp", 1},
        {"integrator", "whitted"},
        {"filter", "box"},
        {"relief", method}}},
      {"camera", {{"position", {0, 0, 0}}, {"look_at", {1, 0.8, 0.6}}, {"fov", 110}}},
      {"materials",
       {{"black",
         {{"type", "diffuse"},
          {"color", 0},
          {"relief", {{"height", {{"type", "sines"}, {"frequency", 4}}}, {"scale", 0.04}}}}}}},
      {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
      {"objects", {{{"type", "gltf"}, {"file", "cube.gltf"}, {"material", "black"}}}}};
}

TEST(DisplacementSeams, CubeWithUnequalUvIslandsStaysClosed) {
  TempDir dir("relief-seams");
  writeGltf(dir / "cube.gltf", islandCube(), false);
  for (const char* method : {"displacement", "hybrid"}) {
    SCOPED_TRACE(method);
    const Scene scene = loadScene(writeSceneFile(dir / "scene.json", insideCubeScene(method)));
    RenderOptions options;
    options.quiet = true;
    Renderer renderer(scene, options);
    ASSERT_EQ(renderer.geometry().records().size(), 1u);
    const Mesh& diced = *renderer.geometry().records().front().mesh;
    EXPECT_GT(diced.triangleCount(), 100u * 12u);  // really diced

    const WeldedTopology topology = weldedTopology(diced);
    std::printf("%s: %zu triangles, %zu welded vertices, %zu boundary edges, V-E+F = %lld\n",
                method, diced.triangleCount(), topology.vertices, topology.boundary,
                topology.euler());
    EXPECT_EQ(topology.degenerate, 0u);
    EXPECT_EQ(topology.boundary, 0u);
    EXPECT_EQ(topology.overused, 0u);
    EXPECT_EQ(topology.misoriented, 0u);
    EXPECT_EQ(topology.euler(), 2);

    RenderStats stats;
    const Image image = renderer.render(&stats);
    const int r = image.channelIndex("R");
    ASSERT_GE(r, 0);
    int escaped = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) escaped += image.at(x, y, r) > 1e-3f;
    EXPECT_EQ(escaped, 0) << "pixels that see the environment through the surface";
  }
}

}  // namespace
}  // namespace relief::test

// UV seams must not crack: a glTF cube whose six faces are six UV islands of different texel
// density (the same world edge is 0.45 long in UV on one side of a seam and 0.08 on the other)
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
constexpr float kIsland[6] = {0.45f, 0.08f, 0.4f, 0.1f, 0.45f, 0.12f};
constexpr float kOrigin[6][2] = {{0.0f, 0.0f}, {0.5f, 0.0f}, {0.0f, 0.5f},
                                 {0.5f, 0.1f}, {0.5f, 0.5f}, {0.6f, 0.0f}};

GltfMeshData islandCube() {
  GltfMeshData cube = cubeMesh(0.5f);
  cube.doubleSided = true;  // seen from inside
  const glm::vec2 corner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int f = 0; f < 6; ++f)
    for (int c = 0; c < 4; ++c)
      cube.uvs.push_back(glm::vec2(kOrigin[f][0], kOrigin[f][1]) + kIsland[f] * corner[c]);
  return cube;
}

// The camera sits at the cube's centre looking at the middle of one face, wide enough to see
// its four edges and corners.
json insideCubeScene(const std::string& method, const glm::vec3& lookAt, const glm::vec3& up) {
  return json{
      {"render",
       {{"width", 96},
        {"height", 96},
        {"spp", 1},
        {"integrator", "whitted"},
        {"filter", "box"},
        {"relief", method}}},
      {"camera",
       {{"position", {0, 0, 0}},
        {"look_at", {lookAt.x, lookAt.y, lookAt.z}},
        {"up", {up.x, up.y, up.z}},
        {"fov", 110}}},
      {"materials",
       {{"black",
         {{"type", "diffuse"},
          {"color", 0},
          {"relief", {{"height", {{"type", "sines"}, {"frequency", 2}}}, {"scale", 0.08}}}}}}},
      {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
      {"objects", {{{"type", "gltf"}, {"file", "cube.gltf"}, {"material", "black"}}}}};
}

TEST(DisplacementSeams, CubeWithUnequalUvIslandsStaysClosed) {
  TempDir dir("relief-seams");
  writeGltf(dir / "cube.gltf", islandCube(), false);
  // One view per face: every seam is seen (and diced for the view) from both of its sides.
  const std::pair<glm::vec3, glm::vec3> views[6] = {
      {{1, 0, 0}, {0, 1, 0}},  {{-1, 0, 0}, {0, 1, 0}}, {{0, 0, 1}, {0, 1, 0}},
      {{0, 0, -1}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, 1}},  {{0, -1, 0}, {0, 0, 1}}};
  for (const char* method : {"displacement", "hybrid", "auto"})
    for (const auto& [lookAt, up] : views) {
      SCOPED_TRACE(std::string(method) + " looking at (" + std::to_string(lookAt.x) + ", " +
                   std::to_string(lookAt.y) + ", " + std::to_string(lookAt.z) + ")");
      const Scene scene =
          loadScene(writeSceneFile(dir / "scene.json", insideCubeScene(method, lookAt, up)));
      RenderOptions options;
      options.quiet = true;
      Renderer renderer(scene, options);
      ASSERT_EQ(renderer.geometry().records().size(), 1u);
      const Mesh& diced = *renderer.geometry().records().front().mesh;
      EXPECT_GT(diced.triangleCount(), 20u * 12u);  // really diced

      const WeldedTopology topology = weldedTopology(diced);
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
      std::printf(
          "%s view (%g, %g, %g): %zu triangles, %zu boundary edges, V-E+F = %lld, "
          "%d pixels see the environment\n",
          method, lookAt.x, lookAt.y, lookAt.z, diced.triangleCount(), topology.boundary,
          topology.euler(), escaped);
      EXPECT_EQ(escaped, 0) << "pixels that see the environment through the surface";
    }
}

// Dicing and rendering do not depend on the thread count: the same diced mesh and the same
// pixels with one thread and with two.
TEST(DisplacementSeams, SameMeshAndPixelsWhateverTheThreadCount) {
  TempDir dir("relief-seams-threads");
  writeGltf(dir / "cube.gltf", islandCube(), false);
  const Scene scene = loadScene(
      writeSceneFile(dir / "scene.json", insideCubeScene("displacement", {0, 0, 1}, {0, 1, 0})));
  std::vector<Image> images;
  std::vector<Mesh> meshes;
  for (int threads : {1, 2}) {
    RenderOptions options;
    options.quiet = true;
    options.threads = threads;
    Renderer renderer(scene, options);
    meshes.push_back(*renderer.geometry().records().front().mesh);
    RenderStats stats;
    images.push_back(renderer.render(&stats));
  }
  EXPECT_EQ(meshes[0].indices, meshes[1].indices);
  EXPECT_EQ(meshes[0].positions, meshes[1].positions);
  EXPECT_EQ(meshes[0].normals, meshes[1].normals);
  EXPECT_TRUE(bitIdentical(images[0], images[1]));
}

}  // namespace
}  // namespace relief::test

// Meshes that lack what a relief needs. Without normals, the dicer displaces along computed
// (area-weighted, welded) normals instead of h·0. Without UVs, the relief is skipped with one
// warning naming the mesh, for every method alike: all of them render the base material.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "geometry/scene_geometry.h"
#include "scene/procedural.h"
#include "support/cli_helpers.h"
#include "support/mesh_checks.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

constexpr float kHeight = 0.05f;

Scene constantReliefScene(Mesh mesh, const HeightField* height) {
  Scene scene;
  scene.path = "missing attributes test";
  mesh.material = 0;
  scene.meshes.push_back(std::move(mesh));
  MaterialSlot slot;
  slot.name = "raised";
  slot.height = height;
  scene.materials.push_back(slot);
  scene.instances.push_back(MeshInstance{0, glm::mat4(1)});
  scene.render.relief = ReliefMethod::Displacement;
  scene.render.dicingRate = 4;
  return scene;
}

Camera overheadCamera() {
  return Camera::lookAt(glm::vec3(0, 3, 0.5f), glm::vec3(0), glm::vec3(0, 1, 0), 50.0f, 48, 48);
}

TEST(DisplacementWithoutNormals, FollowsComputedNormals) {
  const auto height = makeHeightField(json{{"type", "constant"}, {"value", 1}}, kHeight, "", "t");
  // A flat plane: its computed normal is +Y everywhere, so every vertex rises by exactly h.
  Mesh plane = makePlane(json{{"size", 2}, {"subdivisions", 3}}, "plane without normals");
  plane.normals.clear();
  plane.tangents.clear();
  {
    const SceneGeometry geometry(constantReliefScene(plane, height.get()), overheadCamera());
    const Mesh& diced = *geometry.records().front().mesh;
    ASSERT_GT(diced.triangleCount(), plane.triangleCount());
    for (const glm::vec3& p : diced.positions) ASSERT_FLOAT_EQ(p.y, kHeight);
    EXPECT_TRUE(diced.normals.empty());  // shaded flat, as the base mesh without normals is
  }
  // A closed cube (24 vertices, hard edges, no normals): its corners move along their
  // welded normals, which point out of the cube, and every point diced from them along the
  // interpolation of those: outward, by at most h. Nothing stays on the undisplaced cube.
  const test::GltfMeshData box = test::cubeMesh(0.5f);
  Mesh cube;
  cube.name = "cube without normals";
  cube.positions = box.positions;
  cube.indices = box.indices;
  const glm::vec2 corner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // each face a whole island
  for (size_t v = 0; v < box.positions.size(); ++v) cube.uvs.push_back(corner[v % 4]);
  const SceneGeometry geometry(constantReliefScene(cube, height.get()), overheadCamera());
  const Mesh& diced = *geometry.records().front().mesh;
  ASSERT_GT(diced.triangleCount(), 12u);
  for (const glm::vec3& p : diced.positions) {
    const float outward = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) - 0.5f;
    ASSERT_GT(outward, 0.25f * kHeight) << p.x << " " << p.y << " " << p.z;
    ASSERT_LE(outward, kHeight * 1.0001f) << p.x << " " << p.y << " " << p.z;
  }
  // The corners: along the area-weighted, welded normal of the base cube.
  const std::vector<glm::vec3> normals = weldedVertexNormals(cube);
  for (size_t v = 0; v < cube.positions.size(); ++v) {
    const glm::vec3 expected = cube.positions[v] + kHeight * normals[v];
    EXPECT_LT(glm::length(diced.positions[v] - expected), 1e-6f) << "corner " << v;
  }
  EXPECT_TRUE(test::weldedTopology(diced).closed());
}

// A glTF cube without TEXCOORD_0 under a relief: every method renders what `none` renders.
TEST(ReliefWithoutUvs, IsSkippedForEveryMethodWithOneWarning) {
  test::TempDir dir("relief-no-uvs");
  test::writeGltf(dir / "bare.gltf", test::cubeMesh(0.5f), false);
  auto scene = [&](const std::string& method) {
    return json{
        {"render",
         {{"width", 40},
          {"height", 32},
          {"spp", 2},
          {"integrator", "whitted"},
          {"relief", method}}},
        {"camera", {{"position", {1.4, 1.1, 1.8}}, {"look_at", {0, 0, 0}}, {"fov", 40}}},
        {"materials",
         {{"rough",
           {{"type", "diffuse"},
            {"color", 0.6},
            // h(0, 0) = 0.08 everywhere: a uniform offset if the relief were applied.
            {"relief", {{"height", {{"type", "constant"}, {"value", 1}}}, {"scale", 0.08}}}}}}},
        {"lights", {{{"type", "directional"}, {"direction", {-0.5, -1, -0.3}}, {"irradiance", 2}}}},
        {"objects", {{{"type", "gltf"}, {"file", "bare.gltf"}, {"material", "rough"}}}}};
  };
  const test::RenderResult none = test::renderSceneJson(scene("none"), dir);
  for (const char* method : {"bump", "normal", "parallax", "pom", "hybrid", "displacement"}) {
    SCOPED_TRACE(method);
    const test::RenderResult r = test::renderSceneJson(scene(method), dir);
    EXPECT_TRUE(test::bitIdentical(none.image, r.image))
        << test::differingValues(none.image, r.image) << " values differ from none";
    EXPECT_EQ(r.stats.triangles, none.stats.triangles);  // not diced
  }
}

TEST(ReliefWithoutUvs, WarnsOnceNamingTheMesh) {
  test::TempDir dir("relief-no-uvs-warning");
  test::writeGltf(dir / "bare.gltf", test::cubeMesh(0.5f), false);
  const json scene = {
      {"render", {{"width", 8}, {"height", 8}, {"spp", 1}, {"relief", "bump"}}},
      {"materials",
       {{"rough",
         {{"type", "diffuse"},
          {"relief", {{"height", {{"type", "constant"}, {"value", 1}}}, {"scale", 0.08}}}}}}},
      {"objects", {{{"type", "gltf"}, {"file", "bare.gltf"}, {"material", "rough"}}}}};
  const std::string file = test::writeSceneFile(dir / "scene.json", scene);
  testing::internal::CaptureStderr();
  const Scene loaded = loadScene(file);
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string expected = "no texture coordinates, so its material's relief is skipped";
  const size_t at = err.find(expected);
  ASSERT_NE(at, std::string::npos) << err;
  EXPECT_EQ(err.find(expected, at + 1), std::string::npos) << "warned twice: " << err;
  // The line names the mesh (file and glTF mesh).
  const size_t lineStart = err.rfind('\n', at) == std::string::npos ? 0 : err.rfind('\n', at);
  const std::string line = err.substr(lineStart, at - lineStart);
  EXPECT_NE(line.find("bare.gltf"), std::string::npos) << line;
  EXPECT_NE(line.find("test mesh"), std::string::npos) << line;
  // Loaded without a height on the mesh's material: nothing dices it, nothing bumps it.
  ASSERT_EQ(loaded.meshes.size(), 1u);
  EXPECT_EQ(loaded.materials[loaded.meshes[0].material].height, nullptr);
}

}  // namespace
}  // namespace relief

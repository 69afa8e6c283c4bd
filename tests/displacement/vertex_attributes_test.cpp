// The glTF attributes the dicer carries besides UVs: vertex colours (COLOR_0) and the second
// UV set (TEXCOORD_1) are interpolated onto every vertex it makes, like the UVs, so a diced
// mesh shades as its base did. On a plane whose attributes are affine in position, every diced
// vertex must carry the same affine function of its (undisplaced) position.
#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "geometry/scene_geometry.h"
#include "render/camera.h"
#include "scene/procedural.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

glm::vec4 colourAt(const glm::vec3& p) {
  return {0.5f + 0.25f * p.x, 0.5f - 0.25f * p.z, 0.2f, 1.0f - 0.1f * p.x};
}
glm::vec2 uv1At(const glm::vec3& p) {
  return {2.0f * p.x + 0.5f * p.z, -p.z + 3.0f};
}

constexpr float kHeight = 0.05f;

// A 2 × 2 plane raised by kHeight with displacement and diced for a camera above it; with
// `attributed`, its vertices carry colourAt and uv1At of their positions.
struct DicedPlane {
  std::unique_ptr<HeightField> height;
  Mesh base;
  std::unique_ptr<SceneGeometry> geometry;
  const Mesh& diced() const { return *geometry->records().front().mesh; }
};

DicedPlane dicedPlane(bool attributed) {
  DicedPlane d;
  d.height = makeHeightField(json{{"type", "constant"}, {"value", 1}}, kHeight, "", "t");
  d.base = makePlane(json{{"size", 2}, {"subdivisions", 2}}, "plane");
  for (const glm::vec3& p : d.base.positions) {
    if (!attributed) break;
    d.base.colors.push_back(colourAt(p));
    d.base.uvs1.push_back(uv1At(p));
  }
  Scene scene;
  scene.path = "vertex attributes test";
  d.base.material = 0;
  scene.meshes.push_back(d.base);
  MaterialSlot slot;
  slot.name = "raised";
  slot.height = d.height.get();
  scene.materials.push_back(slot);
  scene.instances.push_back(MeshInstance{0, glm::mat4(1)});
  scene.render.relief = ReliefMethod::Displacement;
  scene.render.dicingRate = 4;
  const Camera camera =
      Camera::lookAt(glm::vec3(0, 3, 0.5f), glm::vec3(0), glm::vec3(0, 1, 0), 50.0f, 48, 48);
  d.geometry = std::make_unique<SceneGeometry>(scene, camera);
  return d;
}

TEST(DicedVertexAttributes, ColoursAndSecondUvsAreInterpolatedOntoNewVertices) {
  const DicedPlane d = dicedPlane(true);
  const Mesh& diced = d.diced();
  ASSERT_GT(diced.triangleCount(), 4 * d.base.triangleCount());
  ASSERT_EQ(diced.colors.size(), diced.vertexCount());
  ASSERT_EQ(diced.uvs1.size(), diced.vertexCount());
  for (size_t v = 0; v < diced.vertexCount(); ++v) {
    const glm::vec3 base = diced.positions[v] - glm::vec3(0, kHeight, 0);  // raised along +Y
    EXPECT_LT(glm::length(diced.colors[v] - colourAt(base)), 1e-5f) << v;
    EXPECT_LT(glm::length(diced.uvs1[v] - uv1At(base)), 1e-5f) << v;
  }
}

TEST(DicedVertexAttributes, MeshesWithoutThemStayWithout) {
  const DicedPlane d = dicedPlane(false);
  ASSERT_GT(d.diced().triangleCount(), d.base.triangleCount());
  EXPECT_TRUE(d.diced().colors.empty());
  EXPECT_TRUE(d.diced().uvs1.empty());
}

}  // namespace
}  // namespace relief

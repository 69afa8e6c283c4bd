// Displaced meshes must stay closed: a UV sphere displaced by fBm noise and diced for a
// camera (fine on screen, coarse behind) is traced from every side with the renderer's own
// Embree scene, and every ray aimed at it must hit (a crack or T-junction lets rays through).
// Topologically, after welding the UV-seam and pole copies by position, the diced mesh must
// be a closed, consistently wound 2-manifold of genus 0: every edge in exactly two
// triangles, once in each direction, and V − E + F = 2.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <tuple>

#include "accel/embree_accel.h"
#include "geometry/scene_geometry.h"
#include "render/camera.h"
#include "scene/procedural.h"
#include "scene/scene.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

constexpr float kRadius = 1.0f, kHeightScale = 0.15f;

// Displacement at two rates, and auto, whose fine and coarse parts meet across the sphere (at
// a low threshold: the default keeps all but 1% of this smooth noise coarse).
struct DicingCase {
  ReliefMethod method;
  float rate;
  float autoThreshold = 0.5f;
};
constexpr DicingCase kCases[] = {{ReliefMethod::Displacement, 4.0f},
                                 {ReliefMethod::Displacement, 1.0f},
                                 {ReliefMethod::Auto, 1.0f, 0.1f}};

// A scene holding one displaced sphere; `height` must outlive it.
Scene displacedSphereScene(const HeightField* height, const DicingCase& c) {
  Scene scene;
  scene.path = "watertight test";
  Mesh sphere = makeSphere(json{{"radius", kRadius}, {"segments", 24}, {"rings", 12}}, "sphere");
  sphere.material = 0;
  scene.meshes.push_back(std::move(sphere));
  MaterialSlot slot;
  slot.name = "displaced";
  slot.height = height;
  scene.materials.push_back(slot);
  scene.instances.push_back(MeshInstance{0, glm::mat4(1)});
  scene.render.relief = c.method;
  scene.render.dicingRate = c.rate;
  scene.render.autoThreshold = c.autoThreshold;
  return scene;
}

std::unique_ptr<HeightField> noiseField() {
  return makeHeightField(
      json{{"type", "noise"}, {"seed", 3}, {"frequency", 4}, {"octaves", 3}, {"amplitude", 1}},
      kHeightScale, "", "watertight test");
}

// Seen from one side only, so the far side is diced coarsely (the off-screen rule) and the
// transition between the two runs across the mesh.
Camera sphereCamera() {
  return Camera::lookAt(glm::vec3(0.5f, 0.8f, 3.5f), glm::vec3(0), glm::vec3(0, 1, 0), 40.0f, 64,
                        48);
}

glm::vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  for (;;) {
    const glm::vec3 v(g(rng), g(rng), g(rng));
    if (glm::length(v) > 1e-3f) return glm::normalize(v);
  }
}

const Mesh& dicedMesh(const SceneGeometry& geometry) {
  EXPECT_EQ(geometry.records().size(), 1u);
  return *geometry.records().front().mesh;
}

TEST(DisplacementWatertight, RaysFromEverySideAlwaysHit) {
  const auto height = noiseField();
  for (const DicingCase& c : kCases) {
    const ReliefMethod method = c.method;
    const float rate = c.rate;
    SCOPED_TRACE(std::string(reliefMethodName(method)) + " at dicing rate " + std::to_string(rate));
    const Scene scene = displacedSphereScene(height.get(), c);
    DicingStats stats;
    const SceneGeometry geometry(scene, sphereCamera(), &stats);
    const Mesh& mesh = dicedMesh(geometry);
    EXPECT_GT(stats.trianglesAfter, 2 * stats.trianglesBefore);  // really diced
    const EmbreeAccel accel(geometry);

    std::mt19937 rng(17);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    int misses = 0, implausible = 0, rays = 0;
    auto fire = [&](const glm::vec3& origin, const glm::vec3& target) {
      Ray ray;
      ray.o = origin;
      ray.d = glm::normalize(target - origin);
      Hit hit;
      ++rays;
      if (!accel.intersect(ray, &hit)) {
        ++misses;
        return;
      }
      // The first hit is on the displaced shell, |h| <= scale.
      const float r = glm::length(ray.o + ray.d * hit.t);
      if (r < kRadius - 1.05f * kHeightScale || r > kRadius + 1.05f * kHeightScale) ++implausible;
    };
    // From a big enclosing sphere toward random points near the centre.
    for (int i = 0; i < 4000; ++i) fire(6.0f * randomUnit(rng), 0.3f * unit(rng) * randomUnit(rng));
    // Straight at points on the diced edges, where a crack would open: from outside along
    // the surface normal, tilted at random.
    for (int i = 0; i < 4000; ++i) {
      const size_t t = std::uniform_int_distribution<size_t>(0, mesh.triangleCount() - 1)(rng);
      const int e = int(unit(rng) * 3) % 3;
      const glm::vec3 a = mesh.positions[mesh.indices[3 * t + e]];
      const glm::vec3 b = mesh.positions[mesh.indices[3 * t + (e + 1) % 3]];
      const glm::vec3 onEdge = a + unit(rng) * (b - a);
      const glm::vec3 outward = glm::normalize(onEdge) + 0.7f * randomUnit(rng);
      fire(onEdge + 3.0f * glm::normalize(outward), onEdge);
    }
    std::printf(
        "%s rate %.0f: %zu triangles (%.3f of the area fine), %d rays, %d misses, "
        "%d implausible hits\n",
        reliefMethodName(method), rate, mesh.triangleCount(), stats.fineAreaFraction, rays, misses,
        implausible);
    // Auto's transitions run across the mesh: some of it fine, some coarse.
    if (method == ReliefMethod::Auto) {
      EXPECT_GT(stats.fineAreaFraction, 0.05f);
      EXPECT_LT(stats.fineAreaFraction, 0.95f);
    }
    EXPECT_EQ(misses, 0);
    EXPECT_EQ(implausible, 0);
  }
}

TEST(DisplacementWatertight, DicedSphereIsAClosedManifold) {
  const auto height = noiseField();
  for (const DicingCase& c : kCases) {
    const ReliefMethod method = c.method;
    const float rate = c.rate;
    SCOPED_TRACE(std::string(reliefMethodName(method)) + " at dicing rate " + std::to_string(rate));
    const Scene scene = displacedSphereScene(height.get(), c);
    const SceneGeometry geometry(scene, sphereCamera());
    const Mesh& mesh = dicedMesh(geometry);

    // Weld by exact position: the dicer moves copies of one point identically.
    auto key = [](const glm::vec3& p) { return std::make_tuple(p.x, p.y, p.z); };
    std::map<std::tuple<float, float, float>, uint32_t> idOf;
    std::vector<uint32_t> welded(mesh.vertexCount());
    for (size_t v = 0; v < mesh.vertexCount(); ++v)
      welded[v] = idOf.emplace(key(mesh.positions[v]), uint32_t(idOf.size())).first->second;

    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    int degenerate = 0;
    for (size_t t = 0; t < mesh.triangleCount(); ++t) {
      const uint32_t w[3] = {welded[mesh.indices[3 * t]], welded[mesh.indices[3 * t + 1]],
                             welded[mesh.indices[3 * t + 2]]};
      if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) {
        ++degenerate;
        continue;
      }
      for (int e = 0; e < 3; ++e) ++directed[{w[e], w[(e + 1) % 3]}];
    }
    int boundary = 0, overused = 0, misoriented = 0;
    std::map<std::pair<uint32_t, uint32_t>, int> undirected;
    for (const auto& [edge, count] : directed) {
      undirected[{std::min(edge.first, edge.second), std::max(edge.first, edge.second)}] += count;
      if (count > 1) ++misoriented;  // the same direction twice: flipped neighbour
    }
    for (const auto& [edge, count] : undirected) {
      if (count == 1) ++boundary;
      if (count > 2) ++overused;
    }
    const long long faces = (long long)(mesh.triangleCount()) - degenerate;
    const long long euler = (long long)(idOf.size()) - (long long)(undirected.size()) + faces;
    std::printf(
        "%s rate %.0f: %zu vertices (%zu welded), %lld faces, %zu edges, %d boundary, "
        "%d over-used, %d misoriented, %d degenerate, V-E+F = %lld\n",
        reliefMethodName(method), rate, mesh.vertexCount(), idOf.size(), faces, undirected.size(),
        boundary, overused, misoriented, degenerate, euler);
    EXPECT_EQ(degenerate, 0);
    EXPECT_EQ(boundary, 0);
    EXPECT_EQ(overused, 0);
    EXPECT_EQ(misoriented, 0);
    EXPECT_EQ(euler, 2);
  }
}

}  // namespace
}  // namespace relief

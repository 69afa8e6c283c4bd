// The dicing rate is a bound on the edges as rendered: a plane displaced by tall sines (walls
// about four times steeper than 45°) is diced, and every on-screen edge of the displaced mesh,
// projected by the render camera and measured here from the mesh itself, must be at most the
// rate — the rule that measured edges before displacement left the walls' edges several times
// longer. The stats must report the same lengths, and a dicing stopped by its depth cap must
// say so, naming the cap and the setting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "geometry/scene_geometry.h"
#include "scene/procedural.h"
#include "support/cli_helpers.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

constexpr float kScale = 0.3f;  // amplitude on a 2×2 plane; slope up to 0.3·2π·2/2 ≈ 1.9

std::unique_ptr<HeightField> steepSines() {
  return makeHeightField(json{{"type", "sines"}, {"frequency", 2}}, kScale, "", "edge test");
}

Camera steepCamera() {
  return Camera::lookAt(glm::vec3(0, 2.4f, 2.2f), glm::vec3(0), glm::vec3(0, 1, 0), 50.0f, 80, 64);
}

Scene steepPlaneScene(const HeightField* height, float rate, int maxDepth = 12) {
  Scene scene;
  scene.path = "edge bound test";
  Mesh plane = makePlane(json{{"size", 2}, {"subdivisions", 2}}, "plane");
  plane.material = 0;
  scene.meshes.push_back(std::move(plane));
  MaterialSlot slot;
  slot.name = "steep";
  slot.height = height;
  scene.materials.push_back(slot);
  scene.instances.push_back(MeshInstance{0, glm::mat4(1)});
  scene.render.relief = ReliefMethod::Displacement;
  scene.render.dicingRate = rate;
  scene.render.dicingMaxDepth = maxDepth;
  return scene;
}

// Projected lengths of the mesh's distinct edges (welded by position) with both ends in
// front of the camera and one inside the frame: measured from the triangles, not the dicer.
std::vector<float> onScreenEdgePixels(const Mesh& mesh, const Camera& camera) {
  std::map<std::tuple<float, float, float>, uint32_t> idOf;
  std::vector<uint32_t> weld(mesh.vertexCount());
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    const glm::vec3& p = mesh.positions[v];
    weld[v] = idOf.emplace(std::make_tuple(p.x, p.y, p.z), uint32_t(v)).first->second;
  }
  std::map<std::pair<uint32_t, uint32_t>, float> pixels;
  const float w = float(camera.width()), h = float(camera.height());
  auto inFrame = [&](const glm::vec2& f) { return f.x >= 0 && f.x <= w && f.y >= 0 && f.y <= h; };
  for (size_t t = 0; t < mesh.triangleCount(); ++t)
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = weld[mesh.indices[3 * t + e]], b = weld[mesh.indices[3 * t + (e + 1) % 3]];
      glm::vec2 fa, fb;
      if (!camera.project(mesh.positions[a], &fa) || !camera.project(mesh.positions[b], &fb))
        continue;
      if (!inFrame(fa) && !inFrame(fb)) continue;
      pixels[{std::min(a, b), std::max(a, b)}] = glm::length(fa - fb);
    }
  std::vector<float> out;
  for (const auto& [edge, px] : pixels) out.push_back(px);
  return out;
}

float nearestRank(std::vector<float> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t rank = std::max<size_t>(1, size_t(std::ceil(p * double(v.size()))));
  return v[rank - 1];
}

TEST(DicingEdgeBound, DisplacedEdgesAreWithinTheRate) {
  const auto height = steepSines();
  for (float rate : {2.0f, 1.0f}) {
    SCOPED_TRACE("rate " + std::to_string(rate));
    const Scene scene = steepPlaneScene(height.get(), rate);
    DicingStats stats;
    const SceneGeometry geometry(scene, steepCamera(), &stats);
    const Mesh& diced = *geometry.records().front().mesh;
    const std::vector<float> px = onScreenEdgePixels(diced, steepCamera());
    ASSERT_GT(px.size(), 1000u);
    const float p99 = nearestRank(px, 0.99), worst = *std::max_element(px.begin(), px.end());
    const size_t over =
        size_t(std::count_if(px.begin(), px.end(), [&](float x) { return x > rate; }));
    std::printf(
        "rate %.0f: %zu triangles, %zu on-screen edges, median %.3f p99 %.3f max %.3f px, "
        "%zu over the rate\n",
        rate, diced.triangleCount(), px.size(), nearestRank(px, 0.5), p99, worst, over);
    EXPECT_LE(p99, rate);
    EXPECT_LE(worst, rate);
    // The stats are the same measurement.
    EXPECT_EQ(stats.edgesOnScreen, px.size());
    EXPECT_FLOAT_EQ(stats.edgePxP99, p99);
    EXPECT_FLOAT_EQ(stats.edgePxMax, worst);
    EXPECT_FLOAT_EQ(stats.edgePxMedian, nearestRank(px, 0.5));
    EXPECT_EQ(stats.edgesOverRate, 0u);
    EXPECT_FLOAT_EQ(stats.rateRequested, rate);
    EXPECT_EQ(dicingShortfall(stats, "displacement"), "");
  }
}

TEST(DicingEdgeBound, ADepthCapThatStopsRefinementIsReportedByName) {
  const auto height = steepSines();
  const Scene scene = steepPlaneScene(height.get(), 1.0f, /*maxDepth=*/3);
  DicingStats stats;
  const SceneGeometry geometry(scene, steepCamera(), &stats);
  const std::vector<float> px = onScreenEdgePixels(*geometry.records().front().mesh, steepCamera());
  const size_t over = size_t(std::count_if(px.begin(), px.end(), [](float x) { return x > 1.0f; }));
  ASSERT_GT(over, 0u);  // three halvings of a 1-unit edge cannot reach 1 px here
  EXPECT_EQ(stats.edgesOverRate, over);
  EXPECT_EQ(stats.edgesAtMaxDepth, over);
  const std::string warning = dicingShortfall(stats, "displacement");
  EXPECT_NE(warning.find("maximum depth of 3"), std::string::npos) << warning;
  EXPECT_NE(warning.find("render.dicing_max_depth"), std::string::npos) << warning;
}

// Through the command line: the keys in --stats, and the warning on stderr.
TEST(DicingEdgeBound, RenderStatsCarryTheAchievedEdgeLengths) {
  test::TempDir dir("relief-edges");
  json scene = {
      {"render",
       {{"width", 80},
        {"height", 64},
        {"spp", 1},
        {"integrator", "whitted"},
        {"relief", "displacement"},
        {"dicing_rate", 1},
        {"dicing_max_depth", 3}}},
      {"camera", {{"position", {0, 2.4, 2.2}}, {"look_at", {0, 0, 0}}, {"fov", 50}}},
      {"materials",
       {{"steep",
         {{"type", "diffuse"},
          {"color", 0.5},
          {"relief", {{"height", {{"type", "sines"}, {"frequency", 2}}}, {"scale", kScale}}}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {0, -1, -0.3}}, {"irradiance", 2}}}},
      {"objects", {{{"type", "plane"}, {"size", 2}, {"subdivisions", 2}, {"material", "steep"}}}}};
  const std::string file = test::writeSceneFile(dir / "steep.json", scene);
  for (int depth : {3, 12}) {
    SCOPED_TRACE("max depth " + std::to_string(depth));
    scene["render"]["dicing_max_depth"] = depth;
    test::writeSceneFile(dir / "steep.json", scene);
    const std::string stats = (dir / "stats.json").string();
    const test::ProcessResult r = test::runRelief(
        {"render", file, "-o", (dir / "steep.exr").string(), "--stats", stats, "--quiet"});
    ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
    std::ifstream in(stats);
    const json s = json::parse(in);
    for (const char* key :
         {"dicing_rate_requested", "dicing_edge_px_median", "dicing_edge_px_p99",
          "dicing_edge_px_max", "dicing_edges_on_screen", "dicing_edges_over_rate"})
      ASSERT_TRUE(s.contains(key) && s[key].is_number()) << key << " in " << s.dump();
    EXPECT_EQ(s["dicing_rate_requested"].get<double>(), 1.0);
    // Memory per displaced triangle (the one plane is all the scene's triangles): the meshes
    // with the larger of dicing's tables and Embree's build peak, over the triangle count;
    // at least the 12 bytes of indices. Embree's build holds more than its finished BVH (its
    // temporary arrays), and the peak must count them.
    ASSERT_TRUE(s.contains("bytes_per_triangle") && s.contains("embree_peak_bytes")) << s.dump();
    const double perTriangle = s["bytes_per_triangle"].get<double>();
    const double embreePeak = s["embree_peak_bytes"].get<double>();
    EXPECT_GT(embreePeak, s["embree_bytes"].get<double>());
    EXPECT_NEAR(perTriangle * s["triangles"].get<double>(),
                s["geometry_bytes"].get<double>() +
                    std::max(s["dicing_peak_bytes"].get<double>(), embreePeak),
                1.0);
    EXPECT_GE(s["peak_memory_bytes"].get<double>(),
              s["geometry_bytes"].get<double>() + embreePeak + s["texture_bytes"].get<double>());
    EXPECT_GT(perTriangle, 12.0);
    EXPECT_GT(s["dicing_edges_on_screen"].get<double>(), 100);
    EXPECT_LE(s["dicing_edge_px_median"].get<double>(), s["dicing_edge_px_p99"].get<double>());
    EXPECT_LE(s["dicing_edge_px_p99"].get<double>(), s["dicing_edge_px_max"].get<double>());
    const bool warned = r.err.find("render.dicing_max_depth") != std::string::npos;
    if (depth == 3) {
      EXPECT_GT(s["dicing_edges_over_rate"].get<double>(), 0);
      EXPECT_GT(s["dicing_edge_px_max"].get<double>(), 1.0);
      EXPECT_TRUE(warned) << r.err;
    } else {
      EXPECT_EQ(s["dicing_edges_over_rate"].get<double>(), 0);
      EXPECT_LE(s["dicing_edge_px_p99"].get<double>(), 1.0);
      EXPECT_LE(s["dicing_edge_px_max"].get<double>(), 1.0);
      EXPECT_FALSE(warned) << r.err;
    }
  }
}

}  // namespace
}  // namespace relief

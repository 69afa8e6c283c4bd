// `--relief normal` agrees with `--relief bump` on stretched UVs (scene/mesh_normal_map.h).
//
// Both scenes are loaded as the renderer loads them; at many points of the mesh the renderer's
// own ShadingPoint (SceneGeometry::shadingPoint, viewed head-on, a footprint of 1e-3 in u and v,
// every normal fix off) is handed to the material each method made, and the shading normals
// are compared:
//   * the default map, baked against the mesh, must give bump's normal (mean angle under 1°,
//     away from the poles and the UV seam);
//   * the slides' image-space map ("normal_map": "image-space") has one world length per unit
//     of UV, so its slopes along u and v are off by the UV stretch. Measured as the regression
//     slope of its tangent-space slopes on bump's, per direction: on the UV sphere 2πR·sinθ /
//     sqrt(4πR²) = 1.77·sinθ along u (the issue's "about 1.75x at the equator, fading toward
//     the poles") and πR / sqrt(4πR²) = 0.89 along v; on a 2×1 plane 2/√2 = 1.41 along u and
//     1/√2 = 0.71 along v.
#include "scene/mesh_normal_map.h"

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>
#include <relief/tangent_frame.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "core/error.h"
#include "geometry/scene_geometry.h"
#include "scene/procedural.h"
#include "scene/scene.h"
#include "support/bsdf_harness.h"
#include "support/cli_helpers.h"
#include "support/relief_helpers.h"
#include "textures/textures.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const json kFixesOff = {
    {"flip_invalid", false}, {"valid_reflection", false}, {"leak_guard", false}};

json reliefScene(const json& height, double scale, const json& object, const json& extra = {}) {
  json relief = {{"height", height}, {"scale", scale}, {"bump", kFixesOff}, {"normal", kFixesOff}};
  if (extra.is_object()) relief.update(extra);
  json o = object;
  o["material"] = "clay";
  return json{{"materials", {{"clay", {{"type", "diffuse"}, {"color", 0.7}, {"relief", relief}}}}},
              {"objects", json::array({o})}};
}

struct Sample {
  vec2 uv;
  vec3 bump, normal;  // tangent space (tangent_frame.h) at the point
};

struct Agreement {
  double meanDeg = 0, maxDeg = 0;
  vec2 worstUv{0};
  size_t points = 0;
};

// Slope of a tangent-space normal along T and B.
vec2 slopes(const vec3& n) {
  return vec2(-n.x / n.z, -n.y / n.z);
}

// Least-squares ratio of the method's slopes to bump's, per direction.
vec2 slopeRatio(const std::vector<Sample>& samples) {
  double xy[2] = {0, 0}, xx[2] = {0, 0};
  for (const Sample& s : samples) {
    const vec2 b = slopes(s.bump), m = slopes(s.normal);
    for (int c = 0; c < 2; ++c) {
      xy[c] += double(m[c]) * b[c];
      xx[c] += double(b[c]) * b[c];
    }
  }
  return vec2(float(xy[0] / xx[0]), float(xy[1] / xx[1]));
}

Agreement agreementOf(const std::vector<Sample>& samples) {
  Agreement a;
  for (const Sample& s : samples) {
    const double d = angleDegrees(s.bump, s.normal);
    a.meanDeg += d;
    if (d > a.maxDeg) a.maxDeg = d, a.worstUv = s.uv;
  }
  a.points = samples.size();
  if (a.points) a.meanDeg /= double(a.points);
  return a;
}

class MeshNormalMapTest : public ::testing::Test {
 protected:
  Scene load(const json& scene, ReliefMethod method) {
    SceneOverrides ov;
    ov.relief = method;
    return loadSceneJson(scene, (dir_ / "scene.json").string(), dir_.path().string(), ov);
  }

  // Bump's and the normal method's shading normals at `perTriangle` points of every triangle
  // whose uv passes `keep`, in the tangent frame there.
  std::vector<Sample> sampleNormals(const json& bumpScene, const json& normalScene, int perTriangle,
                                    const std::function<bool(vec2)>& keep) {
    const Scene bump = load(bumpScene, ReliefMethod::Bump);
    const Scene normal = load(normalScene, ReliefMethod::Normal);
    const SceneGeometry geometry(normal, Camera());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<Sample> out;
    Arena arena;
    for (uint32_t rec = 0; rec < geometry.records().size(); ++rec) {
      const GeometryRecord& r = geometry.records()[rec];
      const Mesh& m = *r.mesh;
      const Material* bumped = bump.materials.at(bump.meshes.at(0).material).shaded;
      const Material* mapped = normal.materials.at(r.material).shaded;
      for (uint32_t prim = 0; prim < m.triangleCount(); ++prim)
        for (int k = 0; k < perTriangle; ++k) {
          float b1 = unit(rng), b2 = unit(rng);
          if (b1 + b2 > 1) b1 = 1 - b1, b2 = 1 - b2;
          Hit hit;
          hit.record = rec;
          hit.prim = prim;
          hit.b1 = b1;
          hit.b2 = b2;
          Ray at;
          at.o = m.positions[m.indices[3 * prim]] * (1 - b1 - b2) +
                 m.positions[m.indices[3 * prim + 1]] * b1 +
                 m.positions[m.indices[3 * prim + 2]] * b2;
          ShadingPoint sp;
          geometry.shadingPoint(hit, at, &sp);
          if (!keep(sp.uv)) continue;
          sp.wo = sp.n;  // head-on
          sp.frontFace = true;
          // A small footprint: bump's own step (half of it) is then far under the height's
          // features, the limit the map is baked for, and the map is magnified.
          sp.hasDifferentials = true;
          sp.dudx = sp.dvdy = 1e-3f;
          sp.dudy = sp.dvdx = 0.0f;
          const TangentBasis tbn = tangentBasis(sp);
          arena.reset();
          Sample s;
          s.uv = sp.uv;
          s.bump = tbn.toTangent(bumped->bsdf(sp, arena)->shadingNormal());
          s.normal = tbn.toTangent(mapped->bsdf(sp, arena)->shadingNormal());
          out.push_back(s);
        }
    }
    return out;
  }

  TempDir dir_{"relief-mesh-normal-map"};
  TempDir cache_{"relief-cache"};
  // Normal maps are baked into the cache folder: keep them in our scratch folder.
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", cache_.path().string()};
};

const json kSphere = {{"type", "sphere"}, {"radius", 1}, {"segments", 64}, {"rings", 32}};
const json kNoise = {{"type", "noise"}, {"frequency", 4}, {"octaves", 2}, {"seed", 3}};

TEST_F(MeshNormalMapTest, SphereNormalMapAgreesWithBump) {
  const json bump = reliefScene(kNoise, 0.08, kSphere);
  const json image = reliefScene(kNoise, 0.08, kSphere, {{"normal_map", "image-space"}});
  // Away from the poles (sinθ ≥ 0.31) and the seam at u = 0 / 1.
  auto body = [](vec2 uv) { return uv.y > 0.1f && uv.y < 0.9f && uv.x > 0.02f && uv.x < 0.98f; };
  const std::vector<Sample> mesh = sampleNormals(bump, bump, 6, body);
  const std::vector<Sample> old = sampleNormals(bump, image, 6, body);
  ASSERT_GT(mesh.size(), 10000u);

  auto band = [](const std::vector<Sample>& s, float v0, float v1) {
    std::vector<Sample> out;
    for (const auto& x : s)
      if ((x.uv.y > v0 && x.uv.y < v1) || (x.uv.y > 1 - v1 && x.uv.y < 1 - v0)) out.push_back(x);
    return out;
  };
  const Agreement agree = agreementOf(mesh), before = agreementOf(old);
  double steepest = 0;
  for (const auto& s : mesh) steepest = std::max(steepest, angleDegrees(s.bump, vec3(0, 0, 1)));
  const vec2 meshEquator = slopeRatio(band(mesh, 0.45f, 0.5f));
  const vec2 oldEquator = slopeRatio(band(old, 0.45f, 0.5f));
  const vec2 oldHigh = slopeRatio(band(old, 0.13f, 0.2f));  // θ 23°..36°: sinθ 0.40..0.59
  std::printf(
      "UV sphere, %zu points (bump slopes up to %.1f deg): mesh map vs bump mean %.3f deg max "
      "%.2f (at uv %.3f %.3f); image-space mean %.3f deg max %.2f; slope ratio u/v at the equator: "
      "mesh %.3f / "
      "%.3f, image-space %.3f / %.3f; image-space at 23-36 deg from the poles %.3f / %.3f\n",
      agree.points, steepest, agree.meanDeg, agree.maxDeg, agree.worstUv.x, agree.worstUv.y,
      before.meanDeg, before.maxDeg, meshEquator.x, meshEquator.y, oldEquator.x, oldEquator.y,
      oldHigh.x, oldHigh.y);
  EXPECT_GT(steepest, 10.0);  // the relief is strong enough to tell the methods apart
  // Its largest errors (a few degrees) are within a texel of the diagonals of the quads next
  // to the poles, where bump's own normal jumps: the quad's two triangles have ∂P/∂u from rings
  // of different radii (0.76 apart between rings 3 and 4).
  EXPECT_LT(agree.meanDeg, 1.0);
  EXPECT_NEAR(meshEquator.x, 1.0, 0.03);
  EXPECT_NEAR(meshEquator.y, 1.0, 0.03);
  // The old path's anisotropy: 1.77 sinθ along u, 0.89 along v. It fails the test the baked
  // map passes, though its errors cancel where sinθ is near 0.5.
  EXPECT_GT(before.meanDeg, 1.0);
  EXPECT_GT(oldEquator.x, 1.65);
  EXPECT_LT(oldEquator.y, 0.95);
  EXPECT_LT(oldHigh.x, 1.1);  // fades toward the poles
}

// A 1024×512 height image, smooth and periodic, as a 16-bit PNG.
std::string writeHeightImage(const fs::path& file, int w, int h) {
  std::vector<float> values(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) / w, v = (y + 0.5) / h;
      values[size_t(y) * w + x] =
          float(0.5 + 0.25 * std::sin(2 * M_PI * 3 * u) * std::sin(2 * M_PI * 2 * v) +
                0.2 * std::sin(2 * M_PI * (5 * u + 3 * v)));
    }
  OIIO::ImageBuf image(OIIO::ImageSpec(w, h, 1, OIIO::TypeUInt16));
  image.set_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 1), OIIO::TypeFloat, values.data());
  EXPECT_TRUE(image.write(file.string())) << image.geterror();
  return file.string();
}

TEST_F(MeshNormalMapTest, StretchedPlaneNormalMapAgreesWithBump) {
  const std::string heights = writeHeightImage(dir_ / "heights.png", 1024, 512);
  const json plane = {{"type", "plane"}, {"size", {2, 1}}};
  const json bump = reliefScene(heights, 0.05, plane, {{"normal_resolution", 512}});
  const json image = reliefScene(heights, 0.05, plane,
                                 {{"normal_resolution", 512}, {"normal_map", "image-space"}});
  auto interior = [](vec2 uv) {
    return uv.x > 0.02f && uv.x < 0.98f && uv.y > 0.02f && uv.y < 0.98f;
  };
  const std::vector<Sample> mesh = sampleNormals(bump, bump, 2000, interior);
  const std::vector<Sample> old = sampleNormals(bump, image, 2000, interior);
  ASSERT_GT(mesh.size(), 3000u);
  const Agreement agree = agreementOf(mesh), before = agreementOf(old);
  const vec2 meshRatio = slopeRatio(mesh), oldRatio = slopeRatio(old);
  double steepest = 0;
  for (const auto& s : mesh) steepest = std::max(steepest, angleDegrees(s.bump, vec3(0, 0, 1)));
  std::printf(
      "2x1 plane, 1024x512 height, %zu points (bump slopes up to %.1f deg): mesh map vs bump "
      "mean %.3f deg max %.2f; image-space mean %.3f deg max %.2f; slope ratio u/v: mesh %.3f / "
      "%.3f, image-space %.3f / %.3f\n",
      agree.points, steepest, agree.meanDeg, agree.maxDeg, before.meanDeg, before.maxDeg,
      meshRatio.x, meshRatio.y, oldRatio.x, oldRatio.y);
  EXPECT_GT(steepest, 10.0);
  EXPECT_LT(agree.meanDeg, 1.0);
  EXPECT_NEAR(meshRatio.x, 1.0, 0.03);
  EXPECT_NEAR(meshRatio.y, 1.0, 0.03);
  EXPECT_GT(before.meanDeg, 2.0);
  EXPECT_GT(oldRatio.x, 1.35);  // 2/√2
  EXPECT_LT(oldRatio.y, 0.75);  // 1/√2
}

// The flagship floor's case: UVs over [0, 4]² (uv_scale 4) on an 8×8 plane. The plane is affine
// and the noise tiles the unit square, so one tile of map serves all 16 repeats, looked up with
// the same uv the height is.
TEST_F(MeshNormalMapTest, RepeatedUvsShareOneTile) {
  const json plane = {{"type", "plane"}, {"size", {8, 8}}, {"uv_scale", {4, 4}}};
  const json scene = reliefScene(kNoise, 0.08, plane);
  const std::vector<Sample> mesh =
      sampleNormals(scene, scene, 3000, [](vec2 uv) { return uv.x < 3.98f && uv.y < 3.98f; });
  size_t outside = 0;
  for (const auto& s : mesh) outside += s.uv.x > 1 || s.uv.y > 1;
  const Agreement agree = agreementOf(mesh);
  std::printf("uv_scale 4 plane, %zu points (%zu outside [0,1]^2): mean %.3f deg max %.2f\n",
              agree.points, outside, agree.meanDeg, agree.maxDeg);
  EXPECT_GT(outside, mesh.size() / 2);
  EXPECT_LT(agree.meanDeg, 1.0);

  const Mesh m = makePlane(plane, "plane");
  const Scene loaded = load(scene, ReliefMethod::Normal);
  const MeshNormalMapLayout layout = meshNormalMapLayout(m, *loaded.materials[0].height, 256);
  EXPECT_EQ(layout.kind, MeshNormalMapLayout::Kind::Tile);
  EXPECT_EQ(layout.width, 256);
  EXPECT_EQ(layout.height, 256);
}

// The same plane with a height that does not repeat over the unit square (frequency 2.25): the
// map covers the UVs' whole box, [0, 4]², looked up through uv_scale and uv_offset.
TEST_F(MeshNormalMapTest, UnrepeatedHeightCoversTheUvBox) {
  const json plane = {{"type", "plane"}, {"size", {8, 8}}, {"uv_scale", {4, 4}}};
  const json sines = {{"type", "sines"}, {"frequency", 2.25}};
  const json scene = reliefScene(sines, 0.05, plane);
  const std::vector<Sample> mesh = sampleNormals(scene, scene, 3000, [](vec2 uv) {
    return uv.x > 0.02f && uv.y > 0.02f && uv.x < 3.98f && uv.y < 3.98f;
  });
  const Agreement agree = agreementOf(mesh);
  double steepest = 0;
  for (const auto& s : mesh) steepest = std::max(steepest, angleDegrees(s.bump, vec3(0, 0, 1)));
  std::printf(
      "uv_scale 4 plane, height of frequency 2.25: %zu points (slopes up to %.1f deg), "
      "mean %.3f deg max %.2f\n",
      agree.points, steepest, agree.meanDeg, agree.maxDeg);
  EXPECT_GT(steepest, 10.0);
  EXPECT_LT(agree.meanDeg, 1.0);

  const Scene loaded = load(scene, ReliefMethod::Normal);
  const MeshNormalMapLayout layout =
      meshNormalMapLayout(makePlane(plane, "plane"), *loaded.materials[0].height, 64);
  EXPECT_EQ(layout.kind, MeshNormalMapLayout::Kind::Box);
  EXPECT_EQ(layout.origin, vec2(0));
  EXPECT_EQ(layout.extent, vec2(4));
  EXPECT_EQ(layout.width, 256);
  EXPECT_EQ(layout.height, 256);
}

// scenes/stress/mirrored-uv.json's plane: its left half has u mirrored, so both halves share
// every texel. Their tangent-space normals are the same (T follows ∂P/∂u, B the handedness), so
// the one map (the mean of both halves' values per texel) serves both.
TEST_F(MeshNormalMapTest, MirroredUvIslandsShareTheirTexels) {
  const json object = {{"type", "gltf"},
                       {"file", sourcePath("scenes/stress/meshes/mirrored_plane.gltf")}};
  const json scene = reliefScene(json{{"type", "sines"}, {"frequency", 2}}, 0.06, object);
  const std::vector<Sample> mesh = sampleNormals(scene, scene, 20, [](vec2) { return true; });
  const Agreement agree = agreementOf(mesh);
  double steepest = 0;
  for (const auto& s : mesh) steepest = std::max(steepest, angleDegrees(s.bump, vec3(0, 0, 1)));
  std::printf("mirrored UV plane: %zu points (slopes up to %.1f deg), mean %.3f deg max %.2f\n",
              agree.points, steepest, agree.meanDeg, agree.maxDeg);
  EXPECT_GT(agree.points, 1000u);
  EXPECT_GT(steepest, 10.0);
  EXPECT_LT(agree.meanDeg, 1.0);
}

// One glTF mesh drawn by three nodes: as is, scaled by 2 and turned 90° and moved. Slopes
// h_u / |∂P/∂u| halve on the scaled one, so it needs its own map; the turned one does not.
TEST_F(MeshNormalMapTest, InstancesWithAnotherScaleGetTheirOwnMap) {
  GltfMeshData quad;
  quad.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  quad.normals.assign(4, glm::vec3(0, 1, 0));
  quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  quad.indices = {0, 2, 1, 0, 3, 2};
  quad.nodes = {glm::mat4(1), glm::scale(glm::mat4(1), glm::vec3(2)),
                glm::rotate(glm::translate(glm::mat4(1), glm::vec3(5, 0, 0)), float(M_PI / 2),
                            glm::vec3(0, 1, 0))};
  writeGltf(dir_ / "quad.gltf", quad, false);
  const json object = {{"type", "gltf"}, {"file", "quad.gltf"}};
  const json sines = {{"type", "sines"}, {"frequency", 2}};
  const json scene = reliefScene(sines, 0.05, object);

  const Scene normal = load(scene, ReliefMethod::Normal);
  ASSERT_EQ(normal.instances.size(), 3u);
  EXPECT_EQ(normal.meshes.size(), 2u);  // the scaled instance's copy
  EXPECT_EQ(normal.instances[0].mesh, normal.instances[2].mesh);
  ASSERT_NE(normal.instances[0].mesh, normal.instances[1].mesh);
  const MaterialSlot& a = normal.materials.at(normal.meshes[normal.instances[0].mesh].material);
  const MaterialSlot& b = normal.materials.at(normal.meshes[normal.instances[1].mesh].material);
  EXPECT_NE(a.shaded, b.shaded);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(load(scene, ReliefMethod::Bump).meshes.size(), 1u);  // only normal maps copy

  const std::vector<Sample> samples = sampleNormals(scene, scene, 2000, [](vec2) { return true; });
  const Agreement agree = agreementOf(samples);
  std::printf("glTF quad drawn 3 times (one scaled by 2): %zu points, mean %.3f deg max %.2f\n",
              agree.points, agree.meanDeg, agree.maxDeg);
  EXPECT_EQ(agree.points, 3u * 2u * 2000u);
  EXPECT_LT(agree.meanDeg, 1.0);
}

// A misspelt "normal_map" is bad input with every method (not only when normal mapping runs).
TEST_F(MeshNormalMapTest, BadNormalMapOptionIsAnInputErrorNamingTheKey) {
  for (ReliefMethod method : {ReliefMethod::Normal, ReliefMethod::Bump}) {
    try {
      load(reliefScene(kNoise, 0.05, kSphere, {{"normal_map", "object"}}), method);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("relief.normal_map"), std::string::npos) << message;
      EXPECT_NE(message.find("\"image-space\""), std::string::npos) << message;
    }
  }
  EXPECT_THROW(
      load(reliefScene(kNoise, 0.05, kSphere, {{"normal_resolution", 1.5}}), ReliefMethod::Normal),
      InputError);
}

// The cache: a second load reuses the file; the height, the mesh and its placement each make
// another one.
TEST_F(MeshNormalMapTest, CacheIsKeyedByHeightMeshAndTransform) {
  TestScene resources;
  const HeightField* h1 = resources.resources().height(
      json{{"type", "sines"}, {"frequency", 3}, {"scale", 0.02}}, "h1");
  const HeightField* h2 = resources.resources().height(
      json{{"type", "sines"}, {"frequency", 3}, {"scale", 0.03}}, "h2");
  const Mesh sphere = makeSphere(json{{"segments", 12}, {"rings", 6}}, "sphere");
  const Mesh finer = makeSphere(json{{"segments", 16}, {"rings", 8}}, "sphere");
  const glm::mat4 moved = glm::translate(glm::mat4(1), glm::vec3(0, 1, 0));
  const CachedMeshNormalMap first = cachedMeshNormalMapFor(sphere, glm::mat4(1), *h1, 64);
  ASSERT_TRUE(fs::exists(first.path));
  EXPECT_EQ(first.layout.kind, MeshNormalMapLayout::Kind::Unit);
  const auto written = fs::last_write_time(first.path);
  EXPECT_EQ(cachedMeshNormalMapFor(sphere, glm::mat4(1), *h1, 64).path, first.path);
  EXPECT_EQ(fs::last_write_time(first.path), written);  // not baked again
  std::set<std::string> paths = {first.path};
  for (const std::string& p : {cachedMeshNormalMapFor(sphere, glm::mat4(1), *h2, 64).path,
                               cachedMeshNormalMapFor(finer, glm::mat4(1), *h1, 64).path,
                               cachedMeshNormalMapFor(sphere, moved, *h1, 64).path,
                               cachedMeshNormalMapFor(sphere, glm::mat4(1), *h1, 128).path,
                               cachedMeshNormalMapFor(sphere, glm::mat4(1), *h1, 64, "m=0.5").path})
    EXPECT_TRUE(paths.insert(p).second) << p;
  for (const auto& entry : fs::directory_iterator(fs::path(first.path).parent_path()))
    EXPECT_EQ(entry.path().extension(), ".png") << entry.path();  // no temporaries left
}

}  // namespace
}  // namespace relief::test

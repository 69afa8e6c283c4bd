// The command line's happy paths: `relief render` of the default scene to EXR (all 14
// channels, coverage and AOVs that match the scene's geometry) and to PNG (the same pixels,
// sRGB-encoded), the --stats JSON, `relief bench --json`, and a bare .glb rendered with no
// scene file at all.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The default scene (scenes/default.json) at 32×24: camera at (0, 1.4, 4.2) looking at the
// sphere's centre (0, 0.6, 0), fov 38°. The top rows look ~8° above the horizon into the sky
// (the 8×8 floor and the quad light at y = 3 are out of view there); the centre pixel is on
// the sphere (radius 0.6, about 5 pixels across); the bottom centre sees the floor.
constexpr int kWidth = 32, kHeight = 24;

std::vector<std::string> renderDefaultArgs(const std::string& out,
                                           std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {
      "render", sourcePath("scenes/default.json"), "-o", out, "--res", "32x24", "--spp", "4",
      "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

TEST(CliRender, DefaultSceneToExrHasAllChannelsAndSensibleAovs) {
  TempDir dir("relief-render");
  const std::string out = (dir / "default.exr").string();
  const ProcessResult r = runRelief(renderDefaultArgs(out));
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Image img = readImage(out);
  ASSERT_EQ(img.width, kWidth);
  ASSERT_EQ(img.height, kHeight);
  const std::vector<std::string> expected = {
      "R",          "G",          "B",        "A",        "N.X",      "N.Y",
      "N.Z",        "Z",          "albedo.R", "albedo.G", "albedo.B", "variance.R",
      "variance.G", "variance.B", "id",       "uv.U",     "uv.V",     "footprint"};
  std::vector<std::string> sortedGot = img.channels, sortedWant = expected;
  std::sort(sortedGot.begin(), sortedGot.end());
  std::sort(sortedWant.begin(), sortedWant.end());
  ASSERT_EQ(sortedGot, sortedWant);

  // Sky corners: nothing hit, so no coverage, no depth, and the environment's radiance
  // (0.25, 0.3, 0.38) exactly.
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{kWidth - 1, 0}}) {
    SCOPED_TRACE("corner (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    EXPECT_EQ(channel(img, x, y, "A"), 0.0f);
    EXPECT_EQ(channel(img, x, y, "Z"), 0.0f);
    EXPECT_EQ(channel(img, x, y, "id"), 0.0f);
    EXPECT_FLOAT_EQ(channel(img, x, y, "R"), 0.25f);
    EXPECT_FLOAT_EQ(channel(img, x, y, "G"), 0.3f);
    EXPECT_FLOAT_EQ(channel(img, x, y, "B"), 0.38f);
  }

  // The sphere at the centre: full coverage, a unit normal facing the camera, depth about
  // |camera − centre| − radius.
  const int cx = kWidth / 2, cy = kHeight / 2;
  EXPECT_EQ(channel(img, cx, cy, "A"), 1.0f);
  const glm::vec3 n(channel(img, cx, cy, "N.X"), channel(img, cx, cy, "N.Y"),
                    channel(img, cx, cy, "N.Z"));
  EXPECT_NEAR(glm::length(n), 1.0f, 1e-3f);
  const glm::vec3 toCamera = glm::normalize(glm::vec3(0, 1.4f, 4.2f) - glm::vec3(0, 0.6f, 0));
  EXPECT_GT(glm::dot(n, toCamera), 0.9f);
  const float expectedDepth = glm::length(glm::vec3(0, 0.8f, 4.2f)) - 0.6f;
  EXPECT_NEAR(channel(img, cx, cy, "Z"), expectedDepth, 0.03f * expectedDepth);
  // The ball's plastic is red.
  EXPECT_GT(channel(img, cx, cy, "albedo.R"), channel(img, cx, cy, "albedo.B"));

  // The floor below the sphere: covered, normal +Y, albedo = the floor's colour.
  const int fy = kHeight - 1;
  EXPECT_EQ(channel(img, cx, fy, "A"), 1.0f);
  EXPECT_NEAR(channel(img, cx, fy, "N.Y"), 1.0f, 1e-4f);
  EXPECT_NEAR(channel(img, cx, fy, "albedo.R"), 0.6f, 1e-4f);
  EXPECT_NEAR(channel(img, cx, fy, "albedo.B"), 0.58f, 1e-4f);
  // The centre rays: two objects, told apart, each seen with a positive UV footprint.
  EXPECT_GT(channel(img, cx, cy, "id"), 0.0f);
  EXPECT_GT(channel(img, cx, fy, "id"), 0.0f);
  EXPECT_NE(channel(img, cx, cy, "id"), channel(img, cx, fy, "id"));
  EXPECT_GT(channel(img, cx, cy, "footprint"), 0.0f);
  EXPECT_GT(channel(img, cx, fy, "footprint"), 0.0f);

  // Every value is finite, radiance and variance are never negative, coverage is in [0, 1].
  const int a = img.channelIndex("A"), vr = img.channelIndex("variance.R");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      for (size_t c = 0; c < img.channels.size(); ++c)
        ASSERT_TRUE(std::isfinite(img.at(x, y, int(c))));
      for (const char* name : {"R", "G", "B"}) ASSERT_GE(channel(img, x, y, name), 0.0f);
      ASSERT_GE(img.at(x, y, vr), 0.0f);
      ASSERT_GE(img.at(x, y, a), 0.0f);
      ASSERT_LE(img.at(x, y, a), 1.0f);
    }

  // Provenance metadata.
  EXPECT_EQ(img.metadata.count("relief:partial"), 0u);
  ASSERT_EQ(img.metadata.count("relief:spp"), 1u);
  EXPECT_EQ(img.metadata.at("relief:spp"), "4");
}

TEST(CliRender, PngHoldsTheSameImageInSrgb) {
  TempDir dir("relief-render");
  const std::string exr = (dir / "a.exr").string(), png = (dir / "a.png").string();
  ProcessResult r = runRelief(renderDefaultArgs(exr));
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  r = runRelief(renderDefaultArgs(png));
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Image linear = readImage(exr), srgb = readImage(png);
  ASSERT_EQ(srgb.width, kWidth);
  ASSERT_EQ(srgb.height, kHeight);
  ASSERT_GE(srgb.channels.size(), 3u);
  // Renders are deterministic, so the PNG is the EXR's colour, encoded and quantised.
  double worst = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      for (int c = 0; c < 3; ++c) {
        const float want = std::min(1.0f, linearToSrgb(linear.at(x, y, c)));
        worst = std::max(worst, double(std::abs(srgb.at(x, y, c) - want)));
      }
  EXPECT_LE(worst, 0.6 / 255.0) << "PNG differs from the sRGB-encoded EXR";
}

TEST(CliRender, StatsJsonHasSensibleValues) {
  TempDir dir("relief-render");
  const std::string out = (dir / "s.exr").string(), statsPath = (dir / "stats.json").string();
  const ProcessResult r =
      runRelief(renderDefaultArgs(out, {"--stats", statsPath, "--integrator", "path"}));
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  std::ifstream in(statsPath);
  ASSERT_TRUE(in) << "no stats file";
  const json s = json::parse(in);
  for (const char* key : {"wall_s", "render_s", "bvh_s", "rays", "rays_per_s", "triangles",
                          "peak_memory_bytes", "spp", "integrator", "width", "height"})
    ASSERT_TRUE(s.contains(key)) << "missing key " << key << " in " << s.dump();
  EXPECT_GT(s["wall_s"].get<double>(), 0);
  EXPECT_GT(s["render_s"].get<double>(), 0);
  EXPECT_LE(s["render_s"].get<double>(), s["wall_s"].get<double>());
  EXPECT_GE(s["bvh_s"].get<double>(), 0);
  EXPECT_LE(s["bvh_s"].get<double>(), s["wall_s"].get<double>());
  // At least one camera ray per sample; the path integrator adds shadow and bounce rays.
  const double cameraRays = double(kWidth) * kHeight * 4;
  EXPECT_GT(s["rays"].get<double>(), cameraRays);
  EXPECT_GT(s["rays_per_s"].get<double>(), 0);
  EXPECT_NEAR(s["rays_per_s"].get<double>(), s["rays"].get<double>() / s["render_s"].get<double>(),
              1e-6 * s["rays_per_s"].get<double>());
  // Plane (2) + UV sphere (96 segments × 48 rings, ~9000) + quad light (2).
  EXPECT_GT(s["triangles"].get<double>(), 8000);
  EXPECT_LT(s["triangles"].get<double>(), 10000);
  // At least the triangles' indices (12 bytes each), which the mesh and Embree share.
  EXPECT_GT(s["peak_memory_bytes"].get<double>(), 12 * s["triangles"].get<double>());
  EXPECT_LT(s["peak_memory_bytes"].get<double>(), 8e9);
  EXPECT_EQ(s["spp"].get<int>(), 4);
  EXPECT_EQ(s["integrator"].get<std::string>(), "path");
  EXPECT_EQ(s["width"].get<int>(), kWidth);
  EXPECT_EQ(s["height"].get<int>(), kHeight);
  if (s.contains("camera_rays")) EXPECT_EQ(s["camera_rays"].get<double>(), cameraRays);
  if (s.contains("partial")) EXPECT_FALSE(s["partial"].get<bool>());
}

TEST(CliBench, JsonReportsFinitePositiveThroughputs) {
  const ProcessResult r = runRelief(
      {"bench", sourcePath("scenes/default.json"), "--res", "32x24", "--spp", "1", "--json"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << "stdout is not JSON: " << r.out;
  for (const char* key :
       {"raw_rays_per_s", "whitted_rays_per_s", "path_rays_per_s", "whitted_ratio", "path_ratio"}) {
    ASSERT_TRUE(j.contains(key)) << "missing " << key << " in " << j.dump();
    ASSERT_TRUE(j[key].is_number()) << key << " = " << j[key].dump();
    const double v = j[key].get<double>();
    EXPECT_TRUE(std::isfinite(v)) << key;
    EXPECT_GT(v, 0) << key;
  }
  EXPECT_NEAR(j["whitted_ratio"].get<double>(),
              j["whitted_rays_per_s"].get<double>() / j["raw_rays_per_s"].get<double>(),
              1e-6 * j["whitted_ratio"].get<double>());
  EXPECT_NEAR(j["path_ratio"].get<double>(),
              j["path_rays_per_s"].get<double>() / j["raw_rays_per_s"].get<double>(),
              1e-6 * j["path_ratio"].get<double>());
}

TEST(CliBench, ReliefMethodsAndDicingRatesOnAReliefScene) {
  const ProcessResult r =
      runRelief({"bench", sourcePath("scenes/flagship.json"), "--res", "48x32", "--spp", "1",
                 "--json", "--repeats", "1", "--dicing-rates", "1,4"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const json j = json::parse(r.out);
  for (const char* method : {"none", "bump", "normal", "displacement"}) {
    SCOPED_TRACE(method);
    ASSERT_TRUE(j["methods"].contains(method));
    const json& m = j["methods"][method];
    for (const char* key : {"render_s", "rays_per_s", "relative_cost"})
      EXPECT_GT(m.at(key).get<double>(), 0) << key;
  }
  EXPECT_DOUBLE_EQ(j["methods"]["none"]["relative_cost"].get<double>(), 1.0);
  EXPECT_NEAR(j["methods"]["bump"]["relative_cost"].get<double>(),
              j["methods"]["bump"]["render_s"].get<double>() /
                  j["methods"]["none"]["render_s"].get<double>(),
              1e-9);
  ASSERT_EQ(j["dicing"].size(), 2u);
  const json& fine = j["dicing"][0];
  const json& coarse = j["dicing"][1];
  EXPECT_EQ(fine["dicing_rate"].get<double>(), 1.0);
  // Finer dicing: more triangles and more memory.
  EXPECT_GT(fine["triangles"].get<double>(), coarse["triangles"].get<double>());
  EXPECT_GT(fine["scene_bytes"].get<double>(), coarse["scene_bytes"].get<double>());
  EXPECT_GE(fine["dicing_s"].get<double>(), 0);

  const ProcessResult bad = runRelief(
      {"bench", sourcePath("scenes/flagship.json"), "--res", "48x32", "--dicing-rates", "1,fast"});
  EXPECT_TRUE(bad.exited && bad.exitCode == 2) << bad.describe();
  EXPECT_NE(bad.err.find("fast"), std::string::npos) << bad.err;
}

TEST(CliRender, PlainGlbRendersWithoutASceneFile) {
  TempDir dir("relief-render");
  const fs::path model = dir / "cube.glb";
  writeGltf(model, cubeMesh(0.5f), true);
  const std::string out = (dir / "cube.exr").string();
  const ProcessResult r =
      runRelief({"render", model.string(), "-o", out, "--res", "32x32", "--spp", "2", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Image img = readImage(out);
  ASSERT_EQ(img.width, 32);
  int covered = 0, empty = 0;
  double litSum = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float a = channel(img, x, y, "A");
      covered += a == 1.0f;
      empty += a == 0.0f;
      if (a == 1.0f) litSum += channel(img, x, y, "G");
    }
  EXPECT_GT(covered, 20) << "the framed cube should cover part of the image";
  EXPECT_GT(empty, 20) << "the framing should leave a margin around the cube";
  EXPECT_EQ(channel(img, 16, 16, "A"), 1.0f) << "the camera should be aimed at the model";
  EXPECT_GT(litSum / std::max(covered, 1), 0.01)
      << "the default sun and sky should light the model";
}

// As the README runs it: from the repository root with relative scene paths, whose relative
// texture and height-image names resolve against the scene's folder exactly once.
TEST(CliRender, RelativeScenePathsFromTheSourceTree) {
  TempDir dir("relief-relative");
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(RELIEF_SOURCE_DIR);
  std::vector<ProcessResult> results;
  for (const char* relief : {"bump", "normal", "displacement"})
    results.push_back(runRelief(
        {"render", "scenes/flagship.json", "-o", (dir / (std::string(relief) + ".png")).string(),
         "--res", "32x24", "--spp", "1", "--relief", relief, "--dicing-rate", "4", "--quiet"}));
  std::filesystem::current_path(before);
  for (const auto& r : results) EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
}

}  // namespace
}  // namespace relief::test

// `relief bake` from the command line: the shipped example and its round trip through
// `relief compare`, a mirrored-UV LOW rendered back without a seam, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

nlohmann::json readJson(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(BakeCli, ShippedExampleBakesAndRoundTrips) {
  TempDir dir("relief-bake-cli");
  const std::string normal = (dir / "normal.png").string();
  const ProcessResult r = runRelief({"bake",
                                     "--low",
                                     sourcePath("scenes/bake/low.gltf"),
                                     "--high",
                                     sourcePath("scenes/bake/high.gltf"),
                                     "-o",
                                     normal,
                                     "--size",
                                     "256",
                                     "--stats",
                                     (dir / "bake.json").string(),
                                     "--miss-mask",
                                     (dir / "mask.png").string(),
                                     "--ao-map",
                                     (dir / "ao.png").string(),
                                     "--ao-samples",
                                     "8",
                                     "--height-map",
                                     (dir / "height.exr").string(),
                                     "--quiet"},
                                    120);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const nlohmann::json stats = readJson(dir / "bake.json");
  EXPECT_EQ(stats["missed_texels"], 0);
  EXPECT_GT(stats["covered_texels"].get<double>(), 0.85 * 256 * 256);
  EXPECT_GT(stats["height_max"].get<double>(), 0.05);  // the rivets stand 0.08 proud
  const Image map = readImage(normal);
  ASSERT_EQ(map.width, 256);
  ASSERT_EQ(map.channels.size(), 3u);
  for (const char* f : {"mask.png", "ao.png", "height.exr"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;

  // The round trip: LOW, LOW + the map, HIGH (reference), same camera and light.
  const std::string out = (dir / "compare").string();
  const ProcessResult c =
      runRelief({"compare", sourcePath("scenes/bake/roundtrip.json"), "-o", out, "--search-path",
                 dir.path().string(), "--res", "96x96", "--spp", "8", "--quiet"},
                180);
  ASSERT_TRUE(c.exited && c.exitCode == 0) << c.describe();
  const nlohmann::json j = readJson(dir / "compare" / "compare.json");
  EXPECT_EQ(j["reference"], "HIGH");
  const auto& low = j["variants"]["LOW"];
  const auto& baked = j["variants"]["LOW + baked map"];
  // Inside the outline the map recovers most of HIGH's shading...
  EXPECT_LT(baked["interior_rmse"].get<double>(), 0.75 * low["interior_rmse"].get<double>());
  // ...and the outline stays LOW's: the seed's "Gotcha!".
  EXPECT_DOUBLE_EQ(baked["silhouette_iou"].get<double>(), low["silhouette_iou"].get<double>());
  EXPECT_LT(baked["silhouette_iou"].get<double>(), 0.99);
  EXPECT_TRUE(std::filesystem::exists(dir / "compare" / "compare.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "compare" / "LOW-baked-map.exr"));
}

// Mirrored UVs (u = |x|): both halves share texels, their tangent frames have opposite
// handedness. HIGH is the plane displaced by a height of (u, v), so it is mirror-symmetric
// and has a crease at the seam x = 0. Baked, then rendered back, the normals next to the
// seam must be as right as anywhere else.
TEST(BakeCli, MirroredUvsRenderBackWithoutASeam) {
  TempDir dir("relief-bake-mirror");
  nlohmann::json scene = {
      {"render", {{"width", 96}, {"height", 64}, {"spp", 4}, {"integrator", "whitted"}}},
      {"camera",
       {{"position", {0, 1.6, 0}}, {"look_at", {0, 0, 0}}, {"up", {0, 0, -1}}, {"fov", 50}}},
      {"materials",
       {{"floor",
         {{"type", "diffuse"},
          {"color", 0.6},
          {"relief",
           {{"height", {{"type", "sines"}, {"amplitude", 1}, {"frequency", 2}}},
            {"scale", 0.04}}}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.3, -1, -0.2}}, {"irradiance", 3}}}},
      {"objects",
       {{{"type", "gltf"},
         {"file", sourcePath("scenes/stress/meshes/mirrored_plane.gltf")},
         {"material", "floor"}}}}};
  const std::string lowScene = writeSceneFile(dir / "low.json", scene);
  const ProcessResult b =
      runRelief({"bake", "--low", lowScene, "--high-displaced", "--dicing-rate", "0.5", "-o",
                 (dir / "mirror.png").string(), "--size", "256", "--bits", "16", "--quiet"},
                120);
  ASSERT_TRUE(b.exited && b.exitCode == 0) << b.describe();

  // LOW with the baked map (no relief), and the displaced reference.
  nlohmann::json mapped = scene;
  mapped["materials"]["floor"] = {{"type", "normalmap"},
                                  {"normals", {{"texture", (dir / "mirror.png").string()}}},
                                  {"material", {{"type", "diffuse"}, {"color", 0.6}}}};
  const std::string mappedScene = writeSceneFile(dir / "mapped.json", mapped);
  const std::string a = (dir / "mapped.exr").string(), ref = (dir / "reference.exr").string();
  ProcessResult r = runRelief({"render", mappedScene, "-o", a, "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  r = runRelief({"render", lowScene, "-o", ref, "--relief", "displacement", "--dicing-rate", "0.5",
                 "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const Image got = readImage(a), want = readImage(ref);
  ASSERT_EQ(got.width, 96);
  const int nx = got.channelIndex("N.X");
  ASSERT_GE(nx, 0);
  // Mean angle per column; the camera looks straight down, so x = 0 is the middle column.
  std::vector<double> column(96, 0.0);
  for (int x = 10; x < 86; ++x) {  // |x| < 0.9 on the plane
    int n = 0;
    for (int y = 8; y < 56; ++y) {
      glm::dvec3 g(got.at(x, y, nx), got.at(x, y, nx + 1), got.at(x, y, nx + 2));
      glm::dvec3 w(want.at(x, y, nx), want.at(x, y, nx + 1), want.at(x, y, nx + 2));
      if (glm::length(g) < 0.5 || glm::length(w) < 0.5) continue;  // off the plane
      const double c = glm::dot(glm::normalize(g), glm::normalize(w));
      column[x] += std::acos(std::clamp(c, -1.0, 1.0)) * 180 / 3.14159265358979;
      ++n;
    }
    ASSERT_GT(n, 30) << "column " << x << " should see the plane";
    column[x] /= n;
  }
  double seam = 0, rest = 0;
  int restCount = 0;
  for (int x = 10; x < 86; ++x) {
    if (std::abs(x - 47.5) < 3) {
      seam = std::max(seam, column[x]);
    } else {
      rest += column[x];
      ++restCount;
    }
  }
  rest /= restCount;
  // Relief this strong tilts normals by ~14°; a frame of the wrong handedness on one half
  // would be off by twice that over that whole half, not only at the seam.
  EXPECT_LT(rest, 3.0) << "degrees, away from the seam";
  EXPECT_LT(seam, 2.0 * rest + 1.0) << "degrees, next to the seam (rest " << rest << ")";
}

TEST(BakeCli, BadInputIsNamedAndLeavesOutputsAlone) {
  TempDir dir("relief-bake-bad");
  const std::string out = (dir / "n.png").string();
  writeTextFile(out, "keep me");
  auto bakeWith = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"bake", "-o", out, "--size", "32", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args);
  };
  // LOW without UVs: a cube written with positions and normals only.
  writeGltf(dir / "cube.gltf", cubeMesh(), false);
  ProcessResult r = bakeWith(
      {"--low", (dir / "cube.gltf").string(), "--high", sourcePath("scenes/bake/high.gltf")});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("no UVs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cube.gltf"), std::string::npos) << r.err;
  // HIGH that does not overlap LOW.
  writeSceneFile(dir / "far.json",
                 {{"objects", {{{"type", "sphere"}, {"radius", 1}, {"position", {10, 0, 0}}}}}});
  r = bakeWith(
      {"--low", sourcePath("scenes/bake/low.gltf"), "--high", (dir / "far.json").string()});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("do not overlap"), std::string::npos) << r.err;
  // A HIGH with no geometry, a missing file, a malformed glTF.
  writeTextFile(dir / "broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
  for (const std::string& high :
       {(dir / "missing.gltf").string(), (dir / "broken.gltf").string()}) {
    r = bakeWith({"--low", sourcePath("scenes/bake/low.gltf"), "--high", high});
    EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
    EXPECT_NE(r.err.find(high), std::string::npos) << r.err;
  }
  // Neither or both HIGH options; --high-displaced on a LOW without relief; absurd sizes.
  r = bakeWith({"--low", sourcePath("scenes/bake/low.gltf")});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  r = bakeWith({"--low", sourcePath("scenes/bake/low.gltf"), "--high-displaced"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("relief"), std::string::npos) << r.err;
  r = bakeWith({"--low", sourcePath("scenes/bake/low.gltf"), "--high",
                sourcePath("scenes/bake/high.gltf"), "--size", "100000"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  r = bakeWith({"--low", sourcePath("scenes/bake/low.gltf"), "--high",
                sourcePath("scenes/bake/high.gltf"), "--size", "8", "-o",
                (dir / "n.bmp").string()});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_EQ(readFileBytes(out), "keep me");
  EXPECT_FALSE(std::filesystem::exists(dir / "n.bmp"));
}

}  // namespace
}  // namespace relief::test

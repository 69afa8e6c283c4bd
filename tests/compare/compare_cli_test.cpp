// `relief compare` end to end through the built binary: a tiny relief scene rendered with
// every method must leave one .exr and one .png per method, compare.json with every number
// for every method (finite, the reference scoring a perfect match against itself) and the
// side-by-side compare.png; bad requests (an unknown method, a scene without relief) must
// exit 2 with a message and write no report.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "compare/compare_outputs_helpers.h"
#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr int kWidth = 64, kHeight = 48;
const char* const kMethods[] = {"none", "bump", "normal", "displacement"};

// A bumpy ball on a floor, with or without the ball's relief.
json ballScene(bool withRelief) {
  return bumpyBallScene(320, 240, 16, "whitted", withRelief ? 0.08 : 0.0);
}

using CompareCli = CompareScratch;

TEST_F(CompareCli, WritesEveryImageAndAReportWithEveryNumber) {
  const std::string scene = writeSceneFile(dir_ / "ball.json", ballScene(true));
  const fs::path out = dir_ / "out";
  const ProcessResult r = compare(scene, out.string());
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();

  for (const char* method : kMethods) {
    SCOPED_TRACE(method);
    for (const char* ext : {".exr", ".png"}) {
      const fs::path file = out / (std::string(method) + ext);
      ASSERT_TRUE(fs::exists(file)) << file;
      const Image img = readImage(file.string());
      EXPECT_EQ(img.width, kWidth);
      EXPECT_EQ(img.height, kHeight);
    }
  }

  const std::string text = readFileBytes(out / "compare.json");
  ASSERT_FALSE(text.empty());
  const json report = json::parse(text);
  EXPECT_EQ(report.at("reference"), "displacement");
  ASSERT_TRUE(report.contains("scene"));
  EXPECT_NE(report["scene"].get<std::string>().find("ball.json"), std::string::npos);
  const json& methods = report.at("methods");
  const char* const keys[] = {
      "render_s",       "total_s",      "rays_per_s", "triangles", "peak_memory_bytes",
      "rmse",           "relmse",       "flip",       "psnr",      "silhouette_pixels",
      "silhouette_iou", "interior_rmse"};
  for (const char* method : kMethods) {
    SCOPED_TRACE(method);
    ASSERT_TRUE(methods.contains(method));
    const json& m = methods[method];
    for (const char* key : keys) {
      ASSERT_TRUE(m.contains(key)) << key;
      ASSERT_TRUE(m[key].is_number()) << key << " = " << m[key].dump();
      const double v = m[key].get<double>();
      EXPECT_TRUE(std::isfinite(v)) << key;
      EXPECT_GE(v, 0.0) << key;
    }
    EXPECT_GT(m["render_s"].get<double>(), 0.0);
    EXPECT_GE(m["total_s"].get<double>(), m["render_s"].get<double>());
    EXPECT_GT(m["rays_per_s"].get<double>(), 0.0);
    EXPECT_GT(m["peak_memory_bytes"].get<double>(), 0.0);
    EXPECT_GT(m["triangles"].get<double>(), 0.0);
    EXPECT_LE(m["silhouette_iou"].get<double>(), 1.0);
  }

  // The reference against itself: no error at all.
  const json& ref = methods["displacement"];
  for (const char* key : {"rmse", "relmse", "flip", "silhouette_pixels", "interior_rmse"})
    EXPECT_EQ(ref[key].get<double>(), 0.0) << key;
  EXPECT_EQ(ref["silhouette_iou"].get<double>(), 1.0);
  EXPECT_EQ(ref["psnr"].get<double>(), 100.0);  // identical images: the cap
  // The fakes do differ from it, and only displacement dices the ball.
  for (const char* method : {"none", "bump", "normal"}) {
    EXPECT_GT(methods[method]["rmse"].get<double>(), 0.0) << method;
    EXPECT_LT(methods[method]["triangles"].get<double>(), ref["triangles"].get<double>()) << method;
  }

  const fs::path still = out / "compare.png";
  ASSERT_TRUE(fs::exists(still));
  const Image png = readImage(still.string());
  EXPECT_GE(png.width, 4 * kWidth);  // four columns side by side
  EXPECT_GE(png.height, kHeight);
}

TEST_F(CompareCli, UnknownMethodExitsTwoWithAMessage) {
  const std::string scene = writeSceneFile(dir_ / "ball.json", ballScene(true));
  const fs::path out = dir_ / "out";
  const ProcessResult r = compare(scene, out.string(), {"--methods", "none,wobble"});
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("wobble"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "compare.json"));
}

TEST_F(CompareCli, SceneWithoutReliefExitsTwoWithAMessage) {
  const std::string scene = writeSceneFile(dir_ / "flat.json", ballScene(false));
  const fs::path out = dir_ / "out";
  const ProcessResult r = compare(scene, out.string());
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("relief"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("flat.json"), std::string::npos) << r.err;  // names the file
  EXPECT_FALSE(fs::exists(out / "compare.json"));
}

// A scene with "compare" variants renders one image per variant, scored against the one it
// names; the reference scores zero against itself and a smooth ball differs from a bumpy one.
// A texture is found through --search-path. Malformed blocks exit 2 naming the problem.
TEST_F(CompareCli, VariantsAreRenderedAndScoredAgainstTheirReference) {
  json scene = ballScene(false);
  json objects = scene["objects"];
  json ball = objects.back();
  objects.erase(objects.size() - 1);
  scene["objects"] = objects;  // the floor: shared by every variant
  // The bumpy ball takes its colour from a texture that only the search path finds.
  fs::create_directories(dir_ / "maps");
  Image tex;
  tex.width = tex.height = 4;
  tex.channels = {"R", "G", "B"};
  tex.pixels.assign(4 * 4 * 3, 0.4f);
  writeImage(tex, (dir_ / "maps" / "albedo.exr").string());
  scene["materials"]["bumpy"] = {
      {"type", "diffuse"},
      {"color", {{"texture", "albedo.exr"}}},
      {"relief",
       {{"height", {{"type", "bumps"}, {"frequency", 6}, {"radius", 0.4}}}, {"scale", 0.08}}}};
  scene["render"]["relief"] = "bump";
  json smoothBall = ball, bumpyBall = ball;
  bumpyBall["material"] = "bumpy";
  scene["compare"] = {{"reference", "bumpy"},
                      {"variants",
                       {{{"name", "smooth ball"}, {"objects", {smoothBall}}},
                        {{"name", "bumpy"}, {"objects", {bumpyBall}}}}}};
  const std::string file = writeSceneFile(dir_ / "variants.json", scene);
  const fs::path out = dir_ / "out";
  ProcessResult r = compare(file, out.string());
  EXPECT_EQ(r.exitCode, 2) << "albedo.exr is only on the search path: " << r.describe();
  EXPECT_NE(r.err.find("albedo.exr"), std::string::npos) << r.err;
  r = compare(file, out.string(), {"--search-path", (dir_ / "maps").string()});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const json j = json::parse(readFileBytes(out / "compare.json"));
  EXPECT_EQ(j["reference"], "bumpy");
  EXPECT_EQ(j["variants"]["bumpy"]["rmse"], 0.0);
  EXPECT_GT(j["variants"]["smooth ball"]["rmse"].get<double>(), 0.0);
  for (const char* f : {"smooth-ball.exr", "smooth-ball.png", "bumpy.exr", "compare.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  r = compare(file, out.string(), {"--methods", "none,bump"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("--methods"), std::string::npos) << r.err;
  const json bad[] = {json{{"reference", "nobody"}, {"variants", scene["compare"]["variants"]}},
                      json{{"reference", "bumpy"}, {"variants", json::array()}},
                      json{{"reference", "bumpy"},
                           {"variants",
                            {{{"name", "bumpy"}, {"objects", {bumpyBall}}},
                             {{"name", "bumpy"}, {"objects", {smoothBall}}}}}}};
  const char* const why[] = {"names no variant", "non-empty \"variants\"", "two variants"};
  for (int i = 0; i < 3; ++i) {
    json broken = scene;
    broken["compare"] = bad[i];
    const std::string path = writeSceneFile(dir_ / "broken.json", broken);
    r = compare(path, (dir_ / "broken-out").string());
    EXPECT_EQ(r.exitCode, 2) << r.describe();
    EXPECT_NE(r.err.find(why[i]), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
  }
  // `relief render` of a scene whose objects live in its variants says where they are.
  json onlyVariants = scene;
  onlyVariants.erase("objects");
  const std::string path = writeSceneFile(dir_ / "only.json", onlyVariants);
  r = runRelief({"render", path, "-o", (dir_ / "x.png").string(), "--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("relief compare"), std::string::npos) << r.err;
}

// The bytes the texture cache holds for an image: its MIP chain down to 1x1 at the file's
// channels and pixel format (what texture_bytes counts per file).
size_t mipChainBytesOf(const std::string& file) {
  auto in = OIIO::ImageInput::open(file);
  if (!in) return 0;
  const OIIO::ImageSpec& spec = in->spec();
  size_t w = size_t(spec.width), h = size_t(spec.height), bytes = 0;
  for (;;) {
    bytes += w * h * size_t(spec.nchannels) * spec.format.size();
    if (w == 1 && h == 1) break;
    w = std::max<size_t>(1, w / 2);
    h = std::max<size_t>(1, h / 2);
  }
  return bytes;
}

// peak_memory_bytes is the meshes, the larger of Embree's and dicing's peaks and the textures,
// and the fakes are not free: bump pays for the
// height image it samples, normal mapping for the normal map generated from it, displacement
// for its dicing tables and the height it displaced by; none reads no image.
TEST_F(CompareCli, MemoryCountsGeometryEmbreeDicingAndTextures) {
  // A 64x64 8-bit height image (one channel): 5461 bytes with its MIP chain.
  const std::string height = (dir_ / "height.png").string();
  {
    std::vector<unsigned char> pixels(64 * 64);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        pixels[y * 64 + x] = (unsigned char)(127.5 + 127.5 * std::sin(x * 0.3) * std::cos(y * 0.2));
    auto out = OIIO::ImageOutput::create(height);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(height, OIIO::ImageSpec(64, 64, 1, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    out->close();
  }
  json scene = ballScene(true);
  scene["materials"]["ball"]["relief"]["height"] = "height.png";
  const std::string file = writeSceneFile(dir_ / "image-ball.json", scene);
  const fs::path out = dir_ / "memory";
  const ProcessResult r = compare(file, out.string(), {"--methods", "none,bump,normal"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const json methods = json::parse(readFileBytes(out / "compare.json")).at("methods");
  for (const char* method : kMethods) {
    SCOPED_TRACE(method);
    const json& m = methods.at(method);
    for (const char* key : {"geometry_bytes", "embree_bytes", "embree_peak_bytes",
                            "dicing_peak_bytes", "texture_bytes"})
      ASSERT_TRUE(m.contains(key) && m[key].is_number_unsigned()) << key << " in " << m.dump();
    // The meshes, the larger of Embree's build peak and dicing's tables (freed before the
    // build), and the textures.
    EXPECT_GE(m["embree_peak_bytes"].get<size_t>(), m["embree_bytes"].get<size_t>());
    EXPECT_EQ(
        m["peak_memory_bytes"].get<size_t>(),
        m["geometry_bytes"].get<size_t>() +
            std::max(m["embree_peak_bytes"].get<size_t>(), m["dicing_peak_bytes"].get<size_t>()) +
            m["texture_bytes"].get<size_t>());
    EXPECT_GT(m["geometry_bytes"].get<size_t>(), 0u);
    EXPECT_GT(m["embree_bytes"].get<size_t>(), 0u);
  }
  // The 8-bit height's MIP pyramid as bytes, plus the two float slopes per texel heights keep.
  const size_t heightTexels = 64 * 64 + 32 * 32 + 16 * 16 + 8 * 8 + 4 * 4 + 2 * 2 + 1;
  const size_t heightBytes = heightTexels * (1 + 2 * sizeof(float));
  EXPECT_EQ(methods["none"]["texture_bytes"].get<size_t>(), 0u);
  EXPECT_EQ(methods["bump"]["texture_bytes"].get<size_t>(), heightBytes);
  EXPECT_EQ(methods["displacement"]["texture_bytes"].get<size_t>(), heightBytes);
  // The normal map generated from the height, as the cache holds it.
  std::vector<fs::path> maps;
  for (const auto& entry : fs::recursive_directory_iterator(dir_ / "cache"))
    if (entry.is_regular_file() && entry.path().parent_path().filename() == "normalmaps")
      maps.push_back(entry.path());
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_GT(mipChainBytesOf(maps.front().string()), heightBytes);
  EXPECT_EQ(methods["normal"]["texture_bytes"].get<size_t>(),
            mipChainBytesOf(maps.front().string()));
  // Only displacement dices, and only it reports the achieved edge lengths.
  EXPECT_GT(methods["displacement"]["dicing_peak_bytes"].get<size_t>(), 0u);
  for (const char* method : {"none", "bump", "normal"}) {
    EXPECT_EQ(methods[method]["dicing_peak_bytes"].get<size_t>(), 0u) << method;
    EXPECT_FALSE(methods[method].contains("dicing_edge_px_p99")) << method;
  }
  for (const char* key : {"dicing_rate_requested", "dicing_edge_px_median", "dicing_edge_px_p99",
                          "dicing_edge_px_max"})
    EXPECT_TRUE(methods["displacement"].contains(key)) << key;
  EXPECT_GT(methods["displacement"]["dicing_edge_px_max"].get<double>(), 0.0);
}

}  // namespace
}  // namespace relief::test

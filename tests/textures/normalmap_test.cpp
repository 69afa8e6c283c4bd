// Normal maps from heights (seed slides, section I): exact normals of flat and linear
// heights, orientation (+Y up in the displayed image), wrap vs clamp borders, consistency
// with the bump-mapped normal through normalMapStrengthFor, file round trips and the cache.
#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "textures/normalmap_from_height.h"
#include "textures/test_images.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

OIIO::ImageBuf heightImage(int w, int h, const std::function<float(int col, int row)>& f) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(w, h, 1, OIIO::TypeFloat));
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) {
      const float v = f(col, row);
      buf.setpixel(col, row, &v, 1);
    }
  return buf;
}

vec3 pixel(const OIIO::ImageBuf& b, int col, int row) {
  float v[3];
  b.getpixel(col, row, v, 3);
  return {v[0], v[1], v[2]};
}
vec3 decode(const vec3& encoded) {
  return encoded * 2.0f - vec3(1.0f);
}

TEST(NormalMapFromHeight, FlatHeightGivesExactlyHalfHalfOne) {
  for (bool wrap : {false, true}) {
    const auto n =
        normalMapFromHeight(heightImage(7, 5, [](int, int) { return 0.3f; }), 5.0f, wrap);
    ASSERT_EQ(n.nchannels(), 3);
    ASSERT_EQ(n.spec().width, 7);
    for (int row = 0; row < 5; ++row)
      for (int col = 0; col < 7; ++col) EXPECT_EQ(pixel(n, col, row), vec3(0.5f, 0.5f, 1.0f));
  }
}

TEST(NormalMapFromHeight, LinearRampInIGivesTheAnalyticNormal) {
  const int w = 16, h = 6;
  const float c = 0.8f, a = 3.0f;
  // H = c·i/W with i the column: ΔᵢH = 2c/W (not halved) → N ∝ (−a·2c/W, 0, 1).
  const auto n = normalMapFromHeight(heightImage(w, h, [&](int col, int) { return c * col / w; }),
                                     a, /*wrap=*/false);
  const vec3 expected = glm::normalize(vec3(-a * 2 * c / w, 0, 1));
  for (int row = 0; row < h; ++row)
    for (int col = 1; col < w - 1; ++col) {
      const vec3 got = decode(pixel(n, col, row));
      EXPECT_NEAR(got.x, expected.x, 1e-6f);
      EXPECT_NEAR(got.y, 0.0f, 1e-6f);
      EXPECT_NEAR(got.z, expected.z, 1e-6f);
    }
  // Clamped border: the outside neighbour repeats the edge, so the difference is one step.
  const vec3 edge = decode(pixel(n, 0, 2));
  EXPECT_NEAR(edge.x, glm::normalize(vec3(-a * c / w, 0, 1)).x, 1e-6f);
}

TEST(NormalMapFromHeight, WrapBordersUseTheOppositeEdge) {
  const int w = 8, h = 4;
  const float c = 1.0f, a = 2.0f;
  auto ramp = heightImage(w, h, [&](int col, int) { return c * col / w; });
  const auto wrapped = normalMapFromHeight(ramp, a, true);
  const auto clamped = normalMapFromHeight(ramp, a, false);
  // Column 0 with wrap: H(1) − H(W−1) = c(2 − W)/W (the ramp's cliff), clamp: H(1) − H(0).
  EXPECT_NEAR(decode(pixel(wrapped, 0, 1)).x, glm::normalize(vec3(-a * c * (2.0f - w) / w, 0, 1)).x,
              1e-6f);
  EXPECT_NEAR(decode(pixel(clamped, 0, 1)).x, glm::normalize(vec3(-a * c / w, 0, 1)).x, 1e-6f);
  EXPECT_GT(decode(pixel(wrapped, 0, 1)).x, 0.0f);
  EXPECT_LT(decode(pixel(clamped, 0, 1)).x, 0.0f);
  // Interior pixels do not depend on the border mode.
  EXPECT_EQ(pixel(wrapped, 3, 1), pixel(clamped, 3, 1));
  // Rows wrap too: a height periodic in rows has the same normals everywhere under wrap.
  auto rowsPeriodic =
      heightImage(4, 6, [](int, int row) { return std::sin(2 * float(M_PI) * row / 6); });
  const auto rw = normalMapFromHeight(rowsPeriodic, 1.0f, true);
  EXPECT_NEAR(decode(pixel(rw, 0, 0)).y, -decode(pixel(rw, 0, 3)).y, 1e-6f);
  // Row 0: H(row −1) − H(row 1) = −√3 wrapped, but H(0) − H(1) = −√3/2 clamped.
  EXPECT_NEAR(decode(pixel(rw, 0, 0)).y, glm::normalize(vec3(0, std::sqrt(3.0f), 1)).y, 1e-5f);
  const auto rc = normalMapFromHeight(rowsPeriodic, 1.0f, false);
  EXPECT_NEAR(decode(pixel(rc, 0, 0)).y, glm::normalize(vec3(0, std::sqrt(3.0f) / 2, 1)).y, 1e-5f);
}

TEST(NormalMapFromHeight, HeightRisingUpTheDisplayedImageTiltsNormalsDown) {
  // j counts rows from the bottom, so a height that grows toward the TOP row (row 0) has
  // H(i, j+1) > H(i, j−1): ΔⱼH = +2c/Hpx and Ny = −a·ΔⱼH < 0 — the normal leans away from the
  // uphill direction, toward the bottom of the image (−Y).
  const int w = 4, h = 10;
  const float c = 0.5f, a = 4.0f;
  const auto n = normalMapFromHeight(
      heightImage(w, h, [&](int, int row) { return c * float(h - 1 - row) / h; }), a, false);
  const vec3 expected = glm::normalize(vec3(0, -a * 2 * c / h, 1));
  for (int row = 1; row < h - 1; ++row) {
    const vec3 got = decode(pixel(n, 1, row));
    EXPECT_LT(got.y, 0.0f);
    EXPECT_NEAR(got.y, expected.y, 1e-6f);
    EXPECT_NEAR(got.x, 0.0f, 1e-6f);
    EXPECT_LT(pixel(n, 1, row).y, 0.5f);  // stored green below mid-grey
  }
}

TEST(NormalMapFromHeight, StrengthFormulaMatchesTheBumpNormal) {
  // A sines field sampled on a fine grid: the map with a = normalMapStrengthFor(1, W, Lu)
  // must reproduce the bump normal (−h_u/Lu, +h_v/Lv, 1) of the normal-map frame (T, B = −V, N).
  const auto field = makeHeightField(json{{"type", "sines"}, {"frequency", 2}, {"amplitude", 0.05}},
                                     1.0f, "", "test");
  const int w = 256;
  const float lu = 2.0f, lv = 2.0f;  // square texels on the surface
  const float a = normalMapStrengthFor(1.0f, w, lu);
  EXPECT_FLOAT_EQ(a, w / (2 * lu));
  const auto map = normalMapFromHeight(sampleHeightField(*field, w, w), a, true);
  double worst = 0;
  for (int row = 0; row < w; row += 17)
    for (int col = 0; col < w; col += 13) {
      const vec2 uv((col + 0.5f) / w, (row + 0.5f) / w);
      vec2 g;
      ASSERT_TRUE(field->gradient(uv, &g));
      const vec3 bump = glm::normalize(vec3(-g.x / lu, g.y / lv, 1));
      const vec3 got = glm::normalize(decode(pixel(map, col, row)));
      worst = std::max(worst, double(glm::length(got - bump)));
    }
  // Slope up to 0.05·2π·2/2 ≈ 0.31; central differences over 2 texels lose (2πk/W)²/6 ≈ 1e-3.
  EXPECT_LT(worst, 2e-3);
  // Flipping the sign convention of Y would be off by about the slope.
  const vec2 uv(31.5f / w, 0.5f / w);  // where h_v is largest
  vec2 g;
  field->gradient(uv, &g);
  EXPECT_GT(std::abs(g.y), 0.5f);
  EXPECT_GT(decode(pixel(map, 31, 0)).y * g.y, 0.0f);
}

TEST(SampleHeightField, CellCentresWithRowZeroAtTop) {
  // sines: h(u, v) = sin(2πu)·sin(2πv) with k = 1: sign pattern tells rows apart.
  const auto field = makeHeightField(json{{"type", "sines"}, {"frequency", 1}}, 2.0f, "", "test");
  const int w = 8, h = 4;
  const auto buf = sampleHeightField(*field, w, h);
  ASSERT_EQ(buf.spec().width, w);
  ASSERT_EQ(buf.spec().height, h);
  ASSERT_EQ(buf.nchannels(), 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float v;
      buf.getpixel(x, y, &v, 1);
      const vec2 uv((x + 0.5f) / w, (y + 0.5f) / h);
      EXPECT_NEAR(v, field->eval(uv, vec2(1.0f / w, 0), vec2(0, 1.0f / h)), 1e-6f);
      // The cell filter only shrinks the point value (sinc factors < 1).
      EXPECT_LE(std::abs(v), std::abs(field->eval(uv, vec2(0), vec2(0))) + 1e-6f);
    }
  float top, bottom;
  buf.getpixel(1, 0, &top, 1);         // v = 1/8: sin > 0
  buf.getpixel(1, h - 1, &bottom, 1);  // v = 7/8: sin < 0
  EXPECT_GT(top, 0.0f);
  EXPECT_LT(bottom, 0.0f);
}

TEST(WriteNormalMap, EightSixteenBitAndFloatRoundTrips) {
  const int w = 9, h = 7;
  const auto n = normalMapFromHeight(
      heightImage(w, h,
                  [](int c, int r) { return 0.1f * std::sin(c * 1.3f) * std::cos(r * 0.7f); }),
      6.0f, true);
  for (auto [name, bits] : {std::pair<const char*, int>{"nm8.png", 8},
                            {"nm16.png", 16},
                            {"nm16.tif", 16},
                            {"nmf.exr", 8}}) {
    const std::string path = test::scratchPath(name);
    writeNormalMap(n, path, bits);
    int rw, rh, rc;
    const auto data = test::readImage(path, &rw, &rh, &rc);
    ASSERT_EQ(rw, w);
    ASSERT_EQ(rh, h);
    ASSERT_EQ(rc, 3);
    const bool isFloat = std::string(name).find(".exr") != std::string::npos;
    const float maxCode = bits == 8 ? 255.0f : 65535.0f;
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        for (int ch = 0; ch < 3; ++ch) {
          const float v = pixel(n, c, r)[ch];
          const float stored = data[(r * w + c) * 3 + ch];
          if (isFloat)
            EXPECT_EQ(stored, v);
          else
            EXPECT_NEAR(stored, std::round(maxCode * v) / maxCode, 1e-7f) << name;
        }
    // No temporary files are left next to the result.
    for (const auto& e : std::filesystem::directory_iterator(test::scratchDir()))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  EXPECT_THROW(writeNormalMap(n, test::scratchPath("bad.png"), 12), std::runtime_error);
  EXPECT_THROW(writeNormalMap(n, test::scratchPath("no_such_dir/x.png"), 8), std::runtime_error);
}

TEST(CachedNormalMap, WritesOnceNamedByParametersAndReadsBackAsData) {
  const auto field = makeHeightField(json{{"type", "bumps"}, {"frequency", 2}}, 0.05f, "", "test");
  const std::string path = cachedNormalMapFor(*field, 32, 10.0f);
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_NE(path.find("relief/normalmaps"), std::string::npos) << path;
  EXPECT_NE(path.find(test::scratchDir()), std::string::npos) << path;  // XDG_CACHE_HOME
  const auto stamp = std::filesystem::last_write_time(path);
  EXPECT_EQ(cachedNormalMapFor(*field, 32, 10.0f), path);
  EXPECT_EQ(std::filesystem::last_write_time(path), stamp);  // not rewritten
  EXPECT_NE(cachedNormalMapFor(*field, 32, 11.0f), path);
  EXPECT_NE(cachedNormalMapFor(*field, 64, 10.0f), path);
  EXPECT_NE(cachedNormalMapFor(*field, 32, 10.0f, false), path);

  // Contents: the 16-bit quantisation of the map built in memory.
  const auto expected = normalMapFromHeight(sampleHeightField(*field, 32, 32), 10.0f, true);
  int w, h, c;
  const auto data = test::readImage(path, &w, &h, &c);
  ASSERT_EQ(w, 32);
  ASSERT_EQ(c, 3);
  for (int r = 0; r < 32; ++r)
    for (int col = 0; col < 32; ++col)
      for (int ch = 0; ch < 3; ++ch)
        EXPECT_NEAR(data[(r * 32 + col) * 3 + ch], pixel(expected, col, r)[ch],
                    0.5f / 65535 + 1e-7f);

  // The TextureSystem reads it as a data texture: texel centres return the stored normals.
  const auto tex = makeImageTexture(json::object(), false, path, "test");
  for (int r : {0, 5, 31})
    for (int col : {0, 16, 30}) {
      const vec4 v = tex->eval(vec2((col + 0.5f) / 32, (r + 0.5f) / 32), vec2(0), vec2(0));
      for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(v[ch], data[(r * 32 + col) * 3 + ch], 1e-6f);
    }
  EXPECT_THROW(cachedNormalMapFor(*field, 0, 1.0f), InputError);
}

}  // namespace
}  // namespace relief

// Image and constant textures: texel-centre exactness and orientation (v = 0 is the top
// row), sRGB decoding (before filtering, so minified checkers keep their linear mean),
// channel handling, wrap modes, uv_scale, footprint filtering and error reporting.
#include "textures/textures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"
#include "textures/test_images.h"

namespace relief {
namespace {

using nlohmann::json;
using test::scratchPath;
using test::srgbDecode;
using test::writeImage;

const vec2 kPoint(0.0f);  // zero footprint

vec2 texelCentre(int x, int y, int w, int h) {
  return vec2((x + 0.5f) / w, (y + 0.5f) / h);
}

TEST(ConstantTexture, ReturnsItsValueEverywhereWithUnitAlpha) {
  auto t = makeConstantTexture(Color(0.25f, 0.5f, 2.0f));
  EXPECT_TRUE(t->isConstant());
  for (vec2 uv : {vec2(0), vec2(0.3f, 7.5f), vec2(-4, 1e6f)}) {
    const vec4 v = t->eval(uv, vec2(0.1f, 0), vec2(0, 3));
    EXPECT_EQ(v, vec4(0.25f, 0.5f, 2.0f, 1.0f));
  }
}

// A 5×3 float RGB EXR with a distinct value per texel and channel.
std::string writeRampExr(const std::string& name, int w, int h) {
  std::vector<float> data;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) data.push_back(0.1f * x + 1.0f * y + 10.0f * c);
  const std::string path = scratchPath(name);
  writeImage(path, w, h, 3, data, OIIO::TypeFloat);
  return path;
}

TEST(ImageTexture, FloatTexelCentresReturnStoredValuesWithRowZeroAtTop) {
  const int w = 5, h = 3;
  const std::string path = writeRampExr("ramp.exr", w, h);
  auto t = makeImageTexture(json{{"texture", "ramp.exr"}}, /*srgb=*/true, path, "test");
  EXPECT_FALSE(t->isConstant());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const vec4 v = t->eval(texelCentre(x, y, w, h), kPoint, kPoint);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(v[c], 0.1f * x + 1.0f * y + 10.0f * c, 1e-5f) << x << "," << y << "," << c;
      EXPECT_EQ(v.a, 1.0f);  // no alpha channel → 1; float data is never sRGB-decoded
    }
}

TEST(ImageTexture, EightBitSrgbIsDecodedAndDataIsNot) {
  const int w = 16, h = 16;
  std::vector<uint8_t> codes(w * h * 3);
  for (size_t i = 0; i < codes.size(); ++i) codes[i] = static_cast<uint8_t>((i * 37) % 256);
  const std::string path = scratchPath("codes.png");
  writeImage(path, w, h, 3, codes, OIIO::TypeUInt8);
  auto colour = makeImageTexture(json{{"texture", "codes.png"}}, true, path, "test");
  auto data = makeImageTexture(json{{"texture", "codes.png"}}, false, path, "test");
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const vec2 uv = texelCentre(x, y, w, h);
      const vec4 c = colour->eval(uv, kPoint, kPoint), d = data->eval(uv, kPoint, kPoint);
      for (int ch = 0; ch < 3; ++ch) {
        const float stored = codes[(y * w + x) * 3 + ch] / 255.0f;
        EXPECT_NEAR(d[ch], stored, 1e-6f);
        // The linear copy is stored as half floats: relative error ≤ 2^-11.
        EXPECT_NEAR(c[ch], srgbDecode(stored), 1e-3f * srgbDecode(stored) + 1e-6f);
      }
    }
}

TEST(ImageTexture, SingleChannelReplicatesAndAlphaIsKeptAndChannelPicks) {
  const int w = 4, h = 2;
  std::vector<uint8_t> gray(w * h), rgba(w * h * 4);
  for (int i = 0; i < w * h; ++i) {
    gray[i] = static_cast<uint8_t>(30 * i);
    for (int c = 0; c < 4; ++c) rgba[i * 4 + c] = static_cast<uint8_t>(20 * i + 5 * c + 1);
  }
  writeImage(scratchPath("gray.png"), w, h, 1, gray, OIIO::TypeUInt8);
  writeImage(scratchPath("rgba.png"), w, h, 4, rgba, OIIO::TypeUInt8);
  auto g = makeImageTexture(json::object(), false, scratchPath("gray.png"), "test");
  auto c = makeImageTexture(json::object(), true, scratchPath("rgba.png"), "test");
  auto picked = makeImageTexture(json{{"channel", 2}}, false, scratchPath("rgba.png"), "test");
  auto alpha = makeImageTexture(json{{"channel", 3}}, true, scratchPath("rgba.png"), "test");
  for (int i = 0; i < w * h; ++i) {
    const vec2 uv = texelCentre(i % w, i / w, w, h);
    const vec4 gv = g->eval(uv, kPoint, kPoint);
    EXPECT_NEAR(gv.r, gray[i] / 255.0f, 1e-6f);
    EXPECT_EQ(gv.r, gv.g);
    EXPECT_EQ(gv.r, gv.b);
    EXPECT_EQ(gv.a, 1.0f);
    const vec4 cv = c->eval(uv, kPoint, kPoint);
    EXPECT_NEAR(cv.r, srgbDecode(rgba[i * 4] / 255.0f), 1e-3f);
    EXPECT_NEAR(cv.a, rgba[i * 4 + 3] / 255.0f, 1e-3f);  // alpha is never decoded
    const vec4 pv = picked->eval(uv, kPoint, kPoint);
    EXPECT_NEAR(pv.r, rgba[i * 4 + 2] / 255.0f, 1e-6f);
    EXPECT_EQ(pv.g, pv.r);
    EXPECT_EQ(pv.a, 1.0f);
    // Picking the alpha channel of a colour texture reads it as stored.
    EXPECT_NEAR(alpha->eval(uv, kPoint, kPoint).r, rgba[i * 4 + 3] / 255.0f, 1e-6f);
  }
  EXPECT_THROW(makeImageTexture(json{{"channel", 4}}, false, scratchPath("rgba.png"), "test"),
               InputError);
}

// A w×w checkerboard of single texels, 0 and 1 (8-bit).
std::string writeChecker(const std::string& name, int w) {
  std::vector<uint8_t> texels(w * w);
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) texels[y * w + x] = ((x + y) & 1) ? 255 : 0;
  const std::string path = scratchPath(name);
  writeImage(path, w, w, 1, texels, OIIO::TypeUInt8);
  return path;
}

TEST(ImageTexture, LargeFootprintBlursCheckerboardToItsMean) {
  const int w = 64;
  const std::string path = writeChecker("checker.png", w);
  auto data = makeImageTexture(json::object(), false, path, "test");
  auto colour = makeImageTexture(json::object(), true, path, "test");
  const vec2 uv = texelCentre(10, 21, w, w);  // a white texel
  EXPECT_NEAR(data->eval(uv, kPoint, kPoint).r, 1.0f, 1e-6f);
  EXPECT_NEAR(data->eval(texelCentre(10, 20, w, w), kPoint, kPoint).r, 0.0f, 1e-6f);
  // A footprint of a quarter of the texture (16 texels): well into the MIP chain.
  const vec2 dx(0.25f, 0), dy(0, 0.25f);
  EXPECT_NEAR(data->eval(uv, dx, dy).r, 0.5f, 0.02f);
  // Black and white are 0 and 1 in sRGB as in linear, so the linear mean is also 0.5.
  // Decoding after filtering would give srgbDecode(0.5) ≈ 0.214.
  EXPECT_NEAR(colour->eval(uv, dx, dy).r, 0.5f, 0.02f);
  // A one-texel footprint stays on the finest level; three texels blend toward the mean.
  EXPECT_NEAR(data->eval(uv, vec2(1.0f / w, 0), vec2(0, 1.0f / w)).r, 1.0f, 1e-6f);
  const float blended = data->eval(uv, vec2(3.0f / w, 0), vec2(0, 3.0f / w)).r;
  EXPECT_LT(blended, 0.95f);
  EXPECT_GT(blended, 0.45f);
}

TEST(ImageTexture, WrapModes) {
  const int w = 5, h = 3;
  const std::string path = writeRampExr("ramp_wrap.exr", w, h);
  auto periodic = makeImageTexture(json::object(), false, path, "test");
  auto clamp = makeImageTexture(json{{"wrap", "clamp"}}, false, path, "test");
  auto black = makeImageTexture(json{{"wrap", "black"}}, false, path, "test");
  auto mirror = makeImageTexture(json{{"wrap", "mirror"}}, false, path, "test");
  const vec2 inside = texelCentre(1, 2, w, h);
  const float v12 = 0.1f * 1 + 2.0f;  // red channel of texel (1, 2)
  EXPECT_NEAR(periodic->eval(inside + vec2(3, -2), kPoint, kPoint).r, v12, 1e-5f);
  EXPECT_NEAR(clamp->eval(vec2(1.7f, inside.y), kPoint, kPoint).r, 0.1f * 4 + 2.0f, 1e-5f);
  EXPECT_NEAR(clamp->eval(vec2(-3.0f, inside.y), kPoint, kPoint).r, 2.0f, 1e-5f);
  EXPECT_NEAR(black->eval(vec2(1.5f, inside.y), kPoint, kPoint).r, 0.0f, 1e-6f);
  EXPECT_NEAR(black->eval(inside, kPoint, kPoint).r, v12, 1e-5f);
  // Mirrored: u = 1 + (0.5/w) reflects onto the last column's centre.
  EXPECT_NEAR(mirror->eval(vec2(1.0f + 0.5f / w, inside.y), kPoint, kPoint).r, 0.1f * 4 + 2.0f,
              1e-5f);
  EXPECT_THROW(makeImageTexture(json{{"wrap", "tile"}}, false, path, "scene.json: wood"),
               InputError);
}

TEST(ImageTexture, UvScaleMultipliesCoordinatesAndFootprint) {
  const int w = 64;
  const std::string path = writeChecker("checker_scale.png", w);
  auto plain = makeImageTexture(json::object(), false, path, "test");
  auto scaled = makeImageTexture(json{{"uv_scale", {2.0, 3.0}}}, false, path, "test");
  for (vec2 uv : {vec2(0.1f, 0.2f), vec2(0.37f, 0.81f), vec2(0.9f, 0.05f)}) {
    const vec2 dx(0.01f, 0.002f), dy(-0.001f, 0.012f), s(2, 3);
    EXPECT_NEAR(scaled->eval(uv, dx, dy).r, plain->eval(uv * s, dx * s, dy * s).r, 1e-6f);
  }
  EXPECT_THROW(makeImageTexture(json{{"uv_scale", "big"}}, false, path, "test"), InputError);
}

TEST(ImageTexture, UvOffsetShiftsCoordinatesAfterTheScale) {
  const int w = 64;
  const std::string path = writeChecker("checker_offset.png", w);
  auto plain = makeImageTexture(json::object(), false, path, "test");
  auto moved = makeImageTexture(json{{"uv_scale", {2.0, 3.0}}, {"uv_offset", {0.25, -0.5}}}, false,
                                path, "test");
  for (vec2 uv : {vec2(0.1f, 0.2f), vec2(0.37f, 0.81f), vec2(0.9f, 0.05f)}) {
    const vec2 dx(0.01f, 0.002f), dy(-0.001f, 0.012f), s(2, 3), o(0.25f, -0.5f);
    EXPECT_NEAR(moved->eval(uv, dx, dy).r, plain->eval(uv * s + o, dx * s, dy * s).r, 1e-6f);
  }
  // One texel over (the checker alternates per texel): the other colour.
  auto shifted = makeImageTexture(json{{"uv_offset", {1.0 / w, 0.0}}}, false, path, "test");
  const vec2 centre(0.5f / w, 0.5f / w);
  EXPECT_NEAR(shifted->eval(centre, kPoint, kPoint).r,
              plain->eval(centre + vec2(1.0f / w, 0), kPoint, kPoint).r, 1e-6f);
  EXPECT_NE(shifted->eval(centre, kPoint, kPoint).r, plain->eval(centre, kPoint, kPoint).r);
  EXPECT_THROW(makeImageTexture(json{{"uv_offset", 0.5}}, false, path, "test"), InputError);
}

TEST(ImageTexture, MissingFileThrowsInputErrorNamingWhereAndPath) {
  const std::string path = scratchPath("does_not_exist.png");
  try {
    makeImageTexture(json{{"texture", "does_not_exist.png"}}, true, path, "scenes/a.json: gold");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("scenes/a.json: gold"), std::string::npos) << message;
    EXPECT_NE(message.find(path), std::string::npos) << message;
  }
  // Not an image at all.
  const std::string junk = scratchPath("junk.png");
  FILE* f = std::fopen(junk.c_str(), "w");
  std::fputs("this is not a PNG", f);
  std::fclose(f);
  EXPECT_THROW(makeImageTexture(json::object(), false, junk, "test"), InputError);
}

TEST(ImageTexture, RewrittenFileIsReloaded) {
  const std::string path = scratchPath("rewritten.exr");
  writeImage(path, 2, 2, 1, std::vector<float>(4, 0.25f), OIIO::TypeFloat);
  EXPECT_NEAR(
      makeImageTexture(json::object(), false, path, "t")->eval(vec2(0.5f), kPoint, kPoint).r, 0.25f,
      1e-6f);
  writeImage(path, 4, 4, 1, std::vector<float>(16, 0.75f), OIIO::TypeFloat);
  EXPECT_NEAR(
      makeImageTexture(json::object(), false, path, "t")->eval(vec2(0.5f), kPoint, kPoint).r, 0.75f,
      1e-6f);
}

TEST(ImageTexture, ConcurrentLookupsAgreeWithSerialOnes) {
  const int w = 64;
  const std::string path = writeChecker("checker_threads.png", w);
  auto t = makeImageTexture(json::object(), true, path, "test");
  auto valueAt = [&](int i) {
    const vec2 uv(0.013f * i, 0.007f * i * i);
    return t->eval(uv, vec2(0.002f * (i % 9), 0), vec2(0, 0.003f * (i % 5))).r;
  };
  std::vector<float> serial(2000);
  for (int i = 0; i < 2000; ++i) serial[i] = valueAt(i);
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      for (int i = k; i < 2000; i += 4) mismatches[k] += valueAt(i) != serial[i];
    });
  for (auto& th : threads) th.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

TEST(ImageTexture, StatsAreAvailable) {
  EXPECT_FALSE(textureSystemStats().empty());
}

}  // namespace
}  // namespace relief

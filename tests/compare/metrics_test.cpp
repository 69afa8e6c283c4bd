// compareImages and friends: closed forms for RMSE / relMSE / PSNR on constant images, exact
// silhouette counts and IoU on hand-drawn 8x8 coverage masks, the interior mask's margin checked
// pixel by pixel against Chebyshev distances worked out by hand, and the colour map's ends,
// monotone lightness and bar orientation.
#include "compare/metrics.h"

#include <gtest/gtest.h>
#include <relief/plugin.h>

#include <cmath>
#include <functional>
#include <stdexcept>

#include "support/rgba_image.h"

namespace relief {
namespace {

using test::makeImage;

Image constant(int w, int h, Color c) {
  return makeImage(w, h, [c](int, int) { return c; });
}

// Coverage from an ASCII mask, '#' = covered; colour grey 0.3 where covered, 0 elsewhere.
Image fromMask(const std::vector<std::string>& rows) {
  const int h = int(rows.size()), w = int(rows[0].size());
  return makeImage(
      w, h, [&](int x, int y) { return Color(rows[y][x] == '#' ? 0.3f : 0.0f); },
      [&](int x, int y) { return rows[y][x] == '#'; });
}

TEST(CompareImages, IdenticalImagesHaveNoError) {
  const Image img = makeImage(
      20, 16, [](int x, int y) { return Color(0.05f * x, 0.03f * y, 0.5f); },
      [](int x, int y) { return x > 4 && y > 3 && x < 15; });
  const ImageErrors e = compareImages(img, img);
  EXPECT_EQ(e.rmse, 0.0);
  EXPECT_EQ(e.relmse, 0.0);
  EXPECT_EQ(e.psnr, kPsnrCap);
  EXPECT_EQ(e.flip, 0.0);
  EXPECT_EQ(e.silhouettePixels, 0);
  EXPECT_EQ(e.silhouetteIou, 1.0);
  EXPECT_EQ(e.interiorRmse, 0.0);
  EXPECT_GT(e.interiorPixels, 0);
}

TEST(CompareImages, ConstantImagesMatchClosedForms) {
  const ImageErrors e = compareImages(constant(8, 8, Color(0.2f)), constant(8, 8, Color(0.5f)));
  EXPECT_NEAR(e.rmse, 0.3, 1e-6);
  EXPECT_NEAR(e.relmse, 0.09 / (0.04 + 0.01), 1e-5);
  EXPECT_NEAR(e.psnr, 10.0 * std::log10(1.0 / 0.09), 1e-4);
  EXPECT_NEAR(e.interiorRmse, 0.3, 1e-6);
  EXPECT_EQ(e.interiorPixels, 64);  // fully covered: no boundary anywhere

  // Per channel: r = (0.1, 0.2, 0.3), t = (0.2, 0.2, 0.6).
  const ImageErrors c = compareImages(constant(4, 4, Color(0.1f, 0.2f, 0.3f)),
                                      constant(4, 4, Color(0.2f, 0.2f, 0.6f)));
  const double mse = (0.01 + 0.0 + 0.09) / 3.0;
  EXPECT_NEAR(c.rmse, std::sqrt(mse), 1e-6);
  EXPECT_NEAR(c.relmse, (0.01 / (0.01 + 0.01) + 0.0 + 0.09 / (0.09 + 0.01)) / 3.0, 1e-5);
  EXPECT_NEAR(c.psnr, 10.0 * std::log10(1.0 / mse), 1e-4);
}

TEST(CompareImages, BlackNanPixelsAndEnergyOnHandMadeImages) {
  // Reference: lit everywhere (0.5) except a dark left column (0.001, not lit); the right
  // column is uncovered in the test.
  const Image ref = makeImage(8, 4, [](int x, int) { return Color(x == 0 ? 0.001f : 0.5f); });
  const Image test = makeImage(
      8, 4,
      [](int x, int y) {
        if (x == 0 || (x == 3 && y < 3)) return Color(0.0f);  // black: 3 lit pixels count
        if (x == 5 && y == 1) return Color(NAN, 0.5f, 0.5f);
        if (x == 7) return Color(0.0f);  // black but uncovered: a silhouette error, not this
        return Color(0.5f);
      },
      [](int x, int) { return x != 7; });
  const ImageErrors e = compareImages(ref, test);
  EXPECT_EQ(e.blackPixels, 3);
  EXPECT_EQ(e.nanPixels, 1);
  // Finite pixels only: reference 31 pixels, test 31 (the NaN one left out of both).
  const double lumRef = 4 * 0.001 + 27 * 0.5, lumTest = (27 - 3 - 4) * 0.5;
  EXPECT_NEAR(e.energy, lumTest / lumRef, 1e-6);
  const ImageErrors same = compareImages(ref, ref);
  EXPECT_EQ(same.blackPixels, 0);
  EXPECT_EQ(same.nanPixels, 0);
  EXPECT_DOUBLE_EQ(same.energy, 1.0);
}

TEST(CompareImages, PsnrIsOnDisplayRangeAndCapped) {
  // 1.5 vs 2: linear RMSE 0.5, but both clamp to 1 for PSNR → identical → cap.
  const ImageErrors e = compareImages(constant(4, 4, Color(1.5f)), constant(4, 4, Color(2.0f)));
  EXPECT_NEAR(e.rmse, 0.5, 1e-6);
  EXPECT_EQ(e.psnr, kPsnrCap);
  // A tiny difference would exceed the cap: 1e-7 → 140 dB.
  const ImageErrors tiny =
      compareImages(constant(4, 4, Color(0.5f)), constant(4, 4, Color(0.5f + 1e-7f)));
  EXPECT_EQ(tiny.psnr, kPsnrCap);
}

TEST(CompareImages, SilhouetteCountsAndIouOnHandMadeMasks) {
  const Image ref = fromMask({"........",  //
                              "........",  //
                              "..####..",  //
                              "..####..",  //
                              "..####..",  //
                              "..####..",  //
                              "........",  //
                              "........"});
  const Image shifted = fromMask({"........",  //
                                  "........",  //
                                  "...####.",  //
                                  "...####.",  //
                                  "...####.",  //
                                  "...####.",  //
                                  "........",  //
                                  "........"});
  ImageErrors e = compareImages(ref, shifted);
  EXPECT_EQ(e.silhouettePixels, 8);        // column 2 (reference only) + column 6 (test only)
  EXPECT_DOUBLE_EQ(e.silhouetteIou, 0.6);  // 12 shared / 20 in either

  const Image grown = fromMask({"........",  //
                                ".######.",  //
                                ".######.",  //
                                ".######.",  //
                                ".######.",  //
                                ".######.",  //
                                ".######.",  //
                                "........"});
  e = compareImages(ref, grown);
  EXPECT_EQ(e.silhouettePixels, 36 - 16);
  EXPECT_DOUBLE_EQ(e.silhouetteIou, 16.0 / 36.0);

  const Image empty = fromMask(std::vector<std::string>(8, "........"));
  e = compareImages(empty, empty);
  EXPECT_EQ(e.silhouettePixels, 0);
  EXPECT_EQ(e.silhouetteIou, 1.0);
  e = compareImages(ref, empty);
  EXPECT_EQ(e.silhouettePixels, 16);
  EXPECT_EQ(e.silhouetteIou, 0.0);
}

TEST(CompareImages, CoverageThresholdIsHalf) {
  Image a = constant(2, 1, Color(0.5f)), b = a;
  a.at(0, 0, 3) = 0.5f;    // covered
  b.at(0, 0, 3) = 0.499f;  // not covered
  EXPECT_EQ(compareImages(a, b).silhouettePixels, 1);
}

TEST(CompareImages, MissingAlphaMeansCoveredEverywhere) {
  Image a = constant(4, 4, Color(0.5f));
  a.channels = {"R", "G", "B", "X"};
  const Image b = fromMask({"....", ".##.", ".##.", "...."});
  const ImageErrors e = compareImages(a, b);
  EXPECT_EQ(e.silhouettePixels, 12);
  EXPECT_DOUBLE_EQ(e.silhouetteIou, 4.0 / 16.0);
}

// An 8x8 square at [4, 11]² in a 16x16 frame, the same in both images.
Image square16() {
  return makeImage(
      16, 16, [](int, int) { return Color(0.4f); },
      [](int x, int y) { return x >= 4 && x <= 11 && y >= 4 && y <= 11; });
}

TEST(InteriorMask, BoundaryIsBothSidesOfTheOutline) {
  const std::vector<uint8_t> b = coverageBoundary(square16());
  int count = 0;
  for (uint8_t v : b) count += v;
  EXPECT_EQ(count, 28 + 32);  // inner ring of the square + 4-neighbours outside (no corners)
  EXPECT_TRUE(b[4 * 16 + 4]);
  EXPECT_TRUE(b[4 * 16 + 3]);
  EXPECT_FALSE(b[3 * 16 + 3]);  // diagonal only
  EXPECT_FALSE(b[5 * 16 + 5]);
}

TEST(InteriorMask, ExcludesPixelsWithinTheMargin) {
  const Image img = square16();
  const std::vector<uint8_t> m0 = interiorMask(img, img, 0);
  int count0 = 0;
  for (uint8_t v : m0) count0 += v;
  EXPECT_EQ(count0, 256 - 60);

  // Chebyshev distance to the nearest boundary pixel, worked out by hand:
  //  (7,7): 3 (to x = 4 or y = 4, inner ring)   (6,7): 2   (5,5): 1
  //  (1,1): 3 (to (3,4) / (4,3))                (1,2): 2 (to (3,4))   (0,8): 3 (to (3,8))
  const std::vector<uint8_t> m1 = interiorMask(img, img, 1), m2 = interiorMask(img, img, 2);
  auto at = [](const std::vector<uint8_t>& m, int x, int y) { return bool(m[y * 16 + x]); };
  EXPECT_TRUE(at(m2, 7, 7));
  EXPECT_FALSE(at(m2, 6, 7));
  EXPECT_TRUE(at(m1, 6, 7));
  EXPECT_FALSE(at(m1, 5, 5));
  EXPECT_TRUE(at(m0, 5, 5));
  EXPECT_TRUE(at(m2, 1, 1));
  EXPECT_FALSE(at(m2, 1, 2));
  EXPECT_TRUE(at(m1, 1, 2));
  EXPECT_TRUE(at(m2, 0, 8));
  EXPECT_FALSE(at(m2, 1, 8));
  // Inside, margin 2 keeps [7, 8]²: 4 pixels.
  int inside = 0;
  for (int y = 4; y <= 11; ++y)
    for (int x = 4; x <= 11; ++x) inside += at(m2, x, y);
  EXPECT_EQ(inside, 4);
}

TEST(InteriorMask, AlsoAvoidsTheTestOutlineAndDisagreements) {
  const Image ref = square16();
  // The test's square is one pixel wider on the right: its outline sits at x = 12 / 13.
  const Image test = makeImage(
      16, 16, [](int, int) { return Color(0.4f); },
      [](int x, int y) { return x >= 4 && x <= 12 && y >= 4 && y <= 11; });
  const std::vector<uint8_t> m = interiorMask(ref, test, 1);
  // (14, 8) is 2 from the reference's outer ring (x = 12) but 1 from the test's (x = 13).
  EXPECT_FALSE(m[8 * 16 + 14]);
  EXPECT_TRUE(interiorMask(ref, ref, 1)[8 * 16 + 14]);
  EXPECT_THROW(interiorMask(ref, test, -1), std::invalid_argument);
}

TEST(CompareImages, InteriorRmseIgnoresSilhouetteErrors) {
  const Image ref = square16();
  // A one-pixel fringe of a different colour right on the outline: a silhouette-style error.
  Image fringe = ref;
  const std::vector<uint8_t> boundary = coverageBoundary(ref);
  for (int i = 0; i < 256; ++i)
    if (boundary[i])
      for (int c = 0; c < 3; ++c) fringe.pixels[size_t(i) * 4 + c] = 1.0f;
  ImageErrors e = compareImages(ref, fringe);
  EXPECT_GT(e.rmse, 0.1);
  EXPECT_EQ(e.interiorRmse, 0.0);
  EXPECT_EQ(e.silhouettePixels, 0);

  // A shading error at the centre: interior RMSE = 0.3 / √(interior pixels).
  Image shaded = ref;
  for (int c = 0; c < 3; ++c) shaded.at(7, 7, c) += 0.3f;
  e = compareImages(ref, shaded);
  ASSERT_GT(e.interiorPixels, 0);
  EXPECT_NEAR(e.interiorRmse, 0.3 / std::sqrt(double(e.interiorPixels)), 1e-6);
  EXPECT_NEAR(e.rmse, 0.3 / 16.0, 1e-6);
}

TEST(CompareImages, RejectsMismatchedImages) {
  EXPECT_THROW(compareImages(constant(8, 8, Color(0)), constant(8, 7, Color(0))),
               std::invalid_argument);
  Image noGreen = constant(8, 8, Color(0));
  noGreen.channels[1] = "Y";
  EXPECT_THROW(compareImages(constant(8, 8, Color(0)), noGreen), std::invalid_argument);
  EXPECT_THROW(absoluteError(constant(2, 2, Color(0)), constant(3, 2, Color(0))),
               std::invalid_argument);
}

TEST(AbsoluteError, IsMeanAbsoluteChannelDifference) {
  const Image a = constant(3, 2, Color(0.1f, 0.5f, 0.9f));
  Image b = constant(3, 2, Color(0.4f, 0.5f, 0.3f));
  b.at(2, 1, 0) = 0.1f;
  const std::vector<float> e = absoluteError(a, b);
  ASSERT_EQ(e.size(), 6u);
  EXPECT_NEAR(e[0], (0.3f + 0.0f + 0.6f) / 3.0f, 1e-6f);
  EXPECT_NEAR(e[5], (0.0f + 0.0f + 0.6f) / 3.0f, 1e-6f);
}

// ---------------------------------------------------------------------------------------------
// Colour map

double relativeLuminance(const std::array<float, 3>& srgb) {
  auto lin = [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); };
  return 0.2126 * lin(srgb[0]) + 0.7152 * lin(srgb[1]) + 0.0722 * lin(srgb[2]);
}

TEST(Magma, EndsAndMonotoneLightness) {
  const auto low = magma(0.0f), high = magma(1.0f);
  EXPECT_LT(low[0] + low[1] + low[2], 0.05f);  // near black
  EXPECT_GT(high[0], 0.95f);                   // pale yellow
  EXPECT_GT(high[1], 0.95f);
  EXPECT_GT(high[2], 0.7f);
  EXPECT_EQ(magma(-1.0f), low);
  EXPECT_EQ(magma(7.0f), high);
  EXPECT_EQ(magma(std::nanf("")), high);
  double previous = -1;
  for (int i = 0; i <= 200; ++i) {
    const double y = relativeLuminance(magma(i / 200.0f));
    ASSERT_GT(y, previous) << i;
    previous = y;
  }
}

TEST(ErrorHeatmap, ScalesByVmaxAndChecksItsInput) {
  const std::vector<float> values = {0.0f, 0.25f, 0.5f, 1.0f, 2.0f, 0.125f};
  const Image img = errorHeatmap(values, 3, 2, 0.5f);
  ASSERT_EQ(img.width, 3);
  ASSERT_EQ(img.height, 2);
  ASSERT_EQ(img.channels, (std::vector<std::string>{"R", "G", "B"}));
  auto pixel = [&](int x, int y) {
    return std::array<float, 3>{img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2)};
  };
  EXPECT_EQ(pixel(0, 0), magma(0.0f));
  EXPECT_EQ(pixel(1, 0), magma(0.5f));
  EXPECT_EQ(pixel(2, 0), magma(1.0f));
  EXPECT_EQ(pixel(0, 1), magma(1.0f));  // above vmax clamps
  EXPECT_EQ(pixel(2, 1), magma(0.25f));
  EXPECT_THROW(errorHeatmap(values, 2, 2, 1.0f), std::invalid_argument);
  EXPECT_THROW(errorHeatmap(values, 3, 2, 0.0f), std::invalid_argument);
}

TEST(ColorBar, OrientationFollowsShape) {
  const Image vertical = colorBar(4, 50, 1.0f);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(vertical.at(2, 0, c), magma(1.0f)[c]);  // top = vmax
    EXPECT_EQ(vertical.at(2, 49, c), magma(0.0f)[c]);
    EXPECT_EQ(vertical.at(0, 20, c), vertical.at(3, 20, c));
  }
  const Image horizontal = colorBar(60, 5, 0.25f);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(horizontal.at(0, 2, c), magma(0.0f)[c]);
    EXPECT_EQ(horizontal.at(59, 2, c), magma(1.0f)[c]);
    EXPECT_EQ(horizontal.at(30, 0, c), horizontal.at(30, 4, c));
  }
  EXPECT_EQ(horizontal.metadata.at("relief:colorbar_max"), std::to_string(0.25f));
}

}  // namespace
}  // namespace relief

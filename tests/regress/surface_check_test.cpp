// The regress "surface" check: the centre-ray channels (id, uv, footprint) do not depend on the
// seed, so a render must see the reference's surfaces wherever the reference is certain of
// them — an object that moved in front of another fails even though coverage is unchanged.
#include <gtest/gtest.h>

#include "image/image.h"
#include "regress/statistics.h"

namespace relief::regress {
namespace {

constexpr int kW = 48, kH = 32, kSpp = 64, kReplicas = 16;

// Two objects filling the frame: object 1 left of `edge`, object 2 from it on; uv = pixel
// centre / 48, footprint one pixel; colour 0.5 with a small variance everywhere.
Image frame(int edge, bool film) {
  Image img;
  img.width = kW;
  img.height = kH;
  img.channels = {"R", "G", "B", "A"};
  if (film) img.channels.insert(img.channels.end(), {"variance.R", "variance.G", "variance.B"});
  img.channels.insert(img.channels.end(), kSurfaceChannels.begin(), kSurfaceChannels.end());
  const size_t nc = img.channels.size();
  img.pixels.assign(size_t(kW) * kH * nc, 0.0f);
  const int id = img.channelIndex("id");
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.5f;
      img.at(x, y, 3) = 1.0f;
      if (film)
        for (int c = 4; c < 7; ++c) img.at(x, y, c) = 1e-4f;
      img.at(x, y, id) = x < edge ? 1.0f : 2.0f;
      img.at(x, y, id + 1) = (x + 0.5f) / kW;
      img.at(x, y, id + 2) = (y + 0.5f) / kW;
      img.at(x, y, id + 3) = 1.0f / kW;
    }
  return img;
}

Reference reference(int edge) {
  Reference ref;
  ref.replicas = kReplicas;
  ref.spp = kSpp;
  ref.mean = frame(edge, false);
  ref.variance.width = kW;
  ref.variance.height = kH;
  ref.variance.channels = {"variance.R", "variance.G", "variance.B", "variance.A"};
  ref.variance.pixels.assign(size_t(kW) * kH * 4, 1e-4f / kReplicas);
  for (size_t i = 3; i < ref.variance.pixels.size(); i += 4) ref.variance.pixels[i] = 0;
  return ref;
}

TEST(RegressSurface, AnObjectThatMovedFailsWhereCoverageCannotSeeIt) {
  const Reference ref = reference(24);
  const Comparison same = compareToReference(frame(24, true), kSpp, ref, Tolerance{});
  ASSERT_NE(same.find("surface"), nullptr);
  EXPECT_TRUE(same.find("surface")->passed) << same.find("surface")->summary;
  EXPECT_EQ(same.surfaceMismatchPixels, 0);
  // The two columns either side of the reference's edge are not certain and are not counted.
  EXPECT_EQ(same.surfaceCertainPixels, int64_t(kW - 2) * kH);

  // The boundary moved by 3 pixels: the render's colour and coverage are those of the
  // reference (same colours, covered everywhere), only the surface channels see it.
  const Comparison moved = compareToReference(frame(27, true), kSpp, ref, Tolerance{});
  EXPECT_TRUE(moved.find("coverage")->passed);
  EXPECT_FALSE(moved.find("surface")->passed);
  EXPECT_EQ(moved.surfaceMismatchPixels, 2 * kH);  // columns 25, 26 (24 is uncertain)
  EXPECT_FALSE(moved.passed);
  Tolerance allow;
  allow.surfaceMismatches = 2 * kH;
  EXPECT_TRUE(compareToReference(frame(27, true), kSpp, ref, allow).find("surface")->passed);
}

TEST(RegressSurface, TheSameObjectShiftedBeyondAFootprintFails) {
  const Reference ref = reference(24);
  Image shifted = frame(24, true);
  const int u = shifted.channelIndex("uv.U");
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) shifted.at(x, y, u) += 2.0f / kW;  // two footprints
  const Comparison c = compareToReference(shifted, kSpp, ref, Tolerance{});
  EXPECT_EQ(c.surfaceMismatchPixels, 64);
  EXPECT_FALSE(c.find("surface")->passed);
}

TEST(RegressSurface, NotCheckedAgainstAReferenceWithoutTheChannels) {
  Reference ref = reference(24);
  Image mean;
  mean.width = kW;
  mean.height = kH;
  mean.channels = {"R", "G", "B", "A"};
  for (size_t i = 0; i < size_t(kW) * kH; ++i)
    mean.pixels.insert(mean.pixels.end(), {0.5f, 0.5f, 0.5f, 1.0f});
  ref.mean = mean;
  const Comparison c = compareToReference(frame(30, true), kSpp, ref, Tolerance{});
  EXPECT_EQ(c.find("surface"), nullptr);
  EXPECT_FALSE(c.surfaceChecked);
}

}  // namespace
}  // namespace relief::regress

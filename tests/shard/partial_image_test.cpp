// The merge of render parts (shard/partial_image.h) on data made up here: Chan et al.'s
// combination against a direct two-pass computation, in any order and with one-sample parts;
// the parsing of --crop/--samples; the plan's checks (different renders, overlaps, what is
// missing, coalesced into rectangles); and whole merges of parts that the film itself
// finished from random samples, against the film's one-pass image of all the samples.
#include "shard/partial_image.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using test::inputErrorOf;

using test::bitIdentical;
using test::inputErrorOf;

// Two-pass mean and M2: the reference the streaming formulas must match.
SampleStats direct(const std::vector<double>& xs) {
  SampleStats s;
  s.n = double(xs.size());
  for (double x : xs) s.mean += x;
  s.mean /= s.n;
  for (double x : xs) s.m2 += (x - s.mean) * (x - s.mean);
  return s;
}

// Radiance-like values: mostly small, a heavy tail (fireflies) now and then.
std::vector<double> randomSamples(std::mt19937& rng, int n) {
  std::lognormal_distribution<double> dist(-1.0, 1.5);
  std::vector<double> xs(n);
  for (auto& x : xs) x = dist(rng);
  return xs;
}

// Splits [0, n) at random into `parts` non-empty ranges.
std::vector<std::pair<int, int>> randomSplit(std::mt19937& rng, int n, int parts) {
  std::vector<int> cuts;
  for (int i = 1; i < n; ++i) cuts.push_back(i);
  std::shuffle(cuts.begin(), cuts.end(), rng);
  cuts.resize(parts - 1);
  cuts.push_back(0);
  cuts.push_back(n);
  std::sort(cuts.begin(), cuts.end());
  std::vector<std::pair<int, int>> ranges;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) ranges.push_back({cuts[i], cuts[i + 1]});
  return ranges;
}

// In double throughout, so the only error is the formulas' own rounding (~1e-16 per step).
constexpr double kDoubleTolerance = 1e-12;

void expectNear(const SampleStats& got, const SampleStats& want) {
  EXPECT_EQ(got.n, want.n);
  EXPECT_NEAR(got.mean, want.mean, kDoubleTolerance * std::abs(want.mean));
  EXPECT_NEAR(got.m2, want.m2, kDoubleTolerance * want.m2 + 1e-300);
  EXPECT_NEAR(varianceOfMean(got), varianceOfMean(want),
              kDoubleTolerance * varianceOfMean(want) + 1e-300);
}

TEST(SampleStatsCombine, MatchesADirectComputationOnRandomData) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + int(rng() % 200), parts = 1 + int(rng() % std::min(n, 6));
    const std::vector<double> xs = randomSamples(rng, n);
    SampleStats merged;
    for (const auto& [b, e] : randomSplit(rng, n, parts)) {
      const SampleStats part = direct({xs.begin() + b, xs.begin() + e});
      // Through what the film writes (the variance of the mean), as relief merge reads it.
      merged = combine(merged, statsFromMeanVariance(part.n, part.mean, varianceOfMean(part)));
    }
    SCOPED_TRACE("trial " + std::to_string(trial));
    expectNear(merged, direct(xs));
  }
}

TEST(SampleStatsCombine, DoesNotDependOnTheOrder) {
  std::mt19937 rng(11);
  const std::vector<double> xs = randomSamples(rng, 64);
  std::vector<SampleStats> parts;
  for (const auto& [b, e] : randomSplit(rng, 64, 7))
    parts.push_back(direct({xs.begin() + b, xs.begin() + e}));
  SampleStats first;
  for (const auto& p : parts) first = combine(first, p);
  for (int perm = 0; perm < 20; ++perm) {
    std::shuffle(parts.begin(), parts.end(), rng);
    SampleStats again;
    for (const auto& p : parts) again = combine(again, p);
    expectNear(again, first);
    // A tree of combinations, not just a left fold.
    const SampleStats left = combine(combine(parts[0], parts[1]), combine(parts[2], parts[3]));
    const SampleStats right = combine(combine(parts[4], parts[5]), parts[6]);
    expectNear(combine(right, left), first);
  }
}

TEST(SampleStatsCombine, OneSamplePartsAndEmptySides) {
  // One sample: the film writes a variance of 0, and M2 = 0 is exactly right for it.
  const SampleStats one = statsFromMeanVariance(1, 2.5, 0.0);
  EXPECT_EQ(one.m2, 0.0);
  EXPECT_EQ(varianceOfMean(one), 0.0);
  SampleStats merged;
  const std::vector<double> xs = {2.5, 0.25, 7.0, 1.0};
  for (double x : xs) merged = combine(merged, statsFromMeanVariance(1, x, 0.0));
  expectNear(merged, direct(xs));
  // An empty side leaves the other as it is.
  const SampleStats s{3, 1.5, 0.75};
  EXPECT_EQ(combine(SampleStats{}, s).m2, s.m2);
  EXPECT_EQ(combine(s, SampleStats{}).mean, s.mean);
  // The variance of the mean round-trips through M2.
  EXPECT_DOUBLE_EQ(statsFromMeanVariance(s.n, s.mean, varianceOfMean(s)).m2, s.m2);
}

TEST(PartSyntax, CropsAndSampleRanges) {
  PixelRect c;
  ASSERT_TRUE(parseCrop("0,16,48,32", &c));
  EXPECT_TRUE((c == PixelRect{0, 16, 48, 32}));
  EXPECT_EQ(formatCrop(c), "0,16,48,32");
  for (const char* bad : {"", "1,2,3", "1,2,3,4,5", "a,b,c,d", "-1,0,4,4", "1, 2,3,4", "1,2,3,4 "})
    EXPECT_FALSE(parseCrop(bad, &c)) << "'" << bad << "'";
  SampleRange r;
  ASSERT_TRUE(parseSampleRange("3:4", &r));
  EXPECT_EQ(r.begin, 3);
  EXPECT_EQ(r.end, 4);
  EXPECT_EQ(formatSampleRange(r), "3:4");
  for (const char* bad : {"", "3", "3:", ":4", "3-4", "-1:2", "1:2:3", "99999999999:1"})
    EXPECT_FALSE(parseSampleRange(bad, &r)) << "'" << bad << "'";
}

// ---------------------------------------------------------------------------------------
// Parts made by the film from random samples.

constexpr int kW = 7, kH = 5, kSpp = 6;

// Sample i of pixel (x, y): deterministic, like the renderer's, with misses (alpha 0) and
// normals that differ within a pixel, so N.length and the Z weighting matter.
RadianceSample sampleAt(int x, int y, int i) {
  std::mt19937 rng(uint32_t(1000 * y + 10 * x + i));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  RadianceSample s;
  const bool hit = u(rng) < 0.7f;
  s.L = Color(u(rng), u(rng) * 3, u(rng) < 0.1f ? 50 * u(rng) : u(rng));
  if (hit) {
    s.alpha = 1;
    s.normal = glm::normalize(vec3(u(rng) - 0.5f, 1.0f, u(rng) - 0.5f));
    s.depth = 1 + 4 * u(rng);
    s.albedo = Color(u(rng), u(rng), u(rng));
  }
  return s;
}

// What relief render writes for the part crop × samples (whole when both are whole).
Image filmImage(const PixelRect& crop, const SampleRange& samples) {
  const bool part = !(crop == PixelRect{0, 0, kW, kH}) || samples.begin != 0 || samples.end != kSpp;
  Film film(crop.width(), crop.height());
  for (int y = crop.y0; y < crop.y1; ++y)
    for (int x = crop.x0; x < crop.x1; ++x)
      for (int i = samples.begin; i < samples.end; ++i)
        film.add(x - crop.x0, y - crop.y0, sampleAt(x, y, i));
  Image img = film.finish(part);
  img.originX = crop.x0;
  img.originY = crop.y0;
  img.fullWidth = kW;
  img.fullHeight = kH;
  img.metadata = {{kMetaFingerprint, "0123456789abcdef"},
                  {kMetaSpp, std::to_string(kSpp)},
                  {kMetaSeed, "0"},
                  {kMetaScene, "made-up.json"},
                  {kMetaFullWidth, std::to_string(kW)},
                  {kMetaFullHeight, std::to_string(kH)}};
  if (part) setPartMetadata(img, crop, samples);
  return img;
}

struct Parts {
  std::vector<PartInfo> info;
  std::vector<Image> images;
  void add(const std::string& name, const PixelRect& crop, const SampleRange& samples) {
    images.push_back(filmImage(crop, samples));
    Image header = images.back();
    header.pixels.clear();
    info.push_back(describePart(name, header));
  }
  Image merge(bool allowIncomplete = false) const {
    return mergeParts(
        info, [&](size_t i) { return images[i]; }, allowIncomplete);
  }
};

Image wholeImage() {
  Image img = filmImage({0, 0, kW, kH}, {0, kSpp});
  img.originX = img.originY = img.fullWidth = img.fullHeight = 0;
  return img;
}

// Float rounding, from the parts' float values (each within 2^-24 relative of the double
// the film had) and the merged value's own rounding: a few ulps. Variance is looser: its
// between-parts term δ²·na·nb/n takes δ from the float-rounded means, so its error is
// ~2^-24·|mean|/|δ| relative, large only where the variance is tiny next to the mean²;
// 1e-5 relative plus 1e-7·mean² absolute covers it (measured here: under 1e-6 relative).
void expectMergedNear(const Image& got, const Image& want) {
  ASSERT_EQ(got.channels, want.channels);
  ASSERT_EQ(got.pixels.size(), want.pixels.size());
  const size_t nc = want.channels.size();
  for (size_t i = 0; i < want.pixels.size(); ++i) {
    const std::string& name = want.channels[i % nc];
    const float a = got.pixels[i], b = want.pixels[i];
    double tol = 4 * 0x1p-24 * std::max(std::abs(a), std::abs(b));
    if (name.rfind("N.", 0) == 0) tol = 1e-6;  // unit vector components
    if (name.rfind("variance.", 0) == 0) {
      const float mean = want.pixels[i - i % nc + want.channelIndex(name.substr(9))];
      tol = 1e-5 * std::abs(b) + 1e-7 * mean * mean;
    }
    ASSERT_NEAR(a, b, tol) << name << " of pixel " << i / nc;
  }
}

TEST(MergeParts, TilesAreCopiedBitForBit) {
  Parts parts;
  parts.add("c.exr", {0, 3, 4, 5}, {0, kSpp});
  parts.add("a.exr", {0, 0, 3, 3}, {0, kSpp});
  parts.add("d.exr", {4, 3, 7, 5}, {0, kSpp});
  parts.add("b.exr", {3, 0, 7, 3}, {0, kSpp});
  const Image merged = parts.merge();
  const Image whole = wholeImage();
  EXPECT_TRUE(bitIdentical(merged, whole));
  // As if rendered in one go: no crop or sample range in the metadata.
  EXPECT_EQ(merged.metadata.count(kMetaCrop), 0u);
  EXPECT_EQ(merged.metadata.count(kMetaSamples), 0u);
  EXPECT_EQ(merged.metadata.at(kMetaFingerprint), "0123456789abcdef");
  EXPECT_EQ(merged.fullWidth, 0);
}

TEST(MergeParts, SampleRangesMatchTheWholeFilmWithinFloatRounding) {
  Parts parts;
  parts.add("s1.exr", {0, 0, kW, kH}, {1, 3});
  parts.add("s0.exr", {0, 0, kW, kH}, {0, 1});  // one sample
  parts.add("s2.exr", {0, 0, kW, kH}, {3, kSpp});
  const Image merged = parts.merge();
  const Image whole = wholeImage();
  expectMergedNear(merged, whole);

  // The same parts in any order give the very same bits (they are combined in sample order).
  Parts reversed;
  reversed.add("s2.exr", {0, 0, kW, kH}, {3, kSpp});
  reversed.add("s0.exr", {0, 0, kW, kH}, {0, 1});
  reversed.add("s1.exr", {0, 0, kW, kH}, {1, 3});
  EXPECT_TRUE(bitIdentical(reversed.merge(), merged));
}

TEST(MergeParts, CropsTimesSampleRanges) {
  Parts parts;
  parts.add("top0.exr", {0, 0, kW, 2}, {0, 2});
  parts.add("top1.exr", {0, 0, kW, 2}, {2, kSpp});
  parts.add("left0.exr", {0, 2, 3, kH}, {0, 5});
  parts.add("left1.exr", {0, 2, 3, kH}, {5, kSpp});
  parts.add("right.exr", {3, 2, kW, kH}, {0, kSpp});
  const Image merged = parts.merge();
  const Image whole = wholeImage();
  expectMergedNear(merged, whole);
  // The part that holds all its samples is copied exactly.
  const size_t nc = whole.channels.size();
  for (int y = 2; y < kH; ++y)
    for (int x = 3; x < kW; ++x)
      EXPECT_EQ(std::memcmp(&merged.pixels[(size_t(y) * kW + x) * nc],
                            &whole.pixels[(size_t(y) * kW + x) * nc], nc * sizeof(float)),
                0);
}

TEST(MergeParts, MissingPiecesAreListedAsRectangles) {
  Parts parts;
  // Four tiles with the bottom-left one missing, and the top-right split into samples with
  // the middle range missing.
  parts.add("tl.exr", {0, 0, 3, 2}, {0, kSpp});
  parts.add("tr0.exr", {3, 0, kW, 2}, {0, 1});
  parts.add("tr2.exr", {3, 0, kW, 2}, {4, kSpp});
  parts.add("br.exr", {3, 2, kW, kH}, {0, kSpp});
  const std::string err = inputErrorOf([&] { parts.merge(); });
  EXPECT_NE(err.find("missing: crop 3,0,7,2 samples 1:4; crop 0,2,3,5 samples 0:6"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("--allow-incomplete"), std::string::npos) << err;

  const Image incomplete = parts.merge(true);
  EXPECT_EQ(incomplete.metadata.at(kMetaPartial), "1");
  EXPECT_EQ(incomplete.metadata.at(kMetaMissing),
            "crop 3,0,7,2 samples 1:4; crop 0,2,3,5 samples 0:6");
  const Image whole = wholeImage();
  const size_t nc = whole.channels.size();
  EXPECT_EQ(std::memcmp(&incomplete.pixels[0], &whole.pixels[0], nc * sizeof(float)), 0);
  for (size_t c = 0; c < nc; ++c) EXPECT_EQ(incomplete.at(0, 4, int(c)), 0.0f);  // nobody's
}

TEST(MergeParts, OverlapsAndOtherRendersAreRefusedNamingTheFiles) {
  {
    Parts parts;
    parts.add("a.exr", {0, 0, kW, kH}, {0, 3});
    parts.add("b.exr", {2, 1, 5, 4}, {2, kSpp});
    const std::string err = inputErrorOf([&] { parts.merge(); });
    EXPECT_NE(err.find("a.exr and b.exr overlap: both hold samples 2:3 of the pixels 2,1,5,4"),
              std::string::npos)
        << err;
  }
  {
    Parts parts;
    parts.add("a.exr", {0, 0, kW, 2}, {0, kSpp});
    parts.add("b.exr", {0, 2, kW, kH}, {0, kSpp});
    parts.images[1].metadata[kMetaSeed] = parts.info[1].header.metadata[kMetaSeed] = "99";
    parts.info[1].fingerprint = "fedcba9876543210";
    const std::string err = inputErrorOf([&] { parts.merge(); });
    EXPECT_NE(err.find("b.exr and a.exr are parts of different renders (relief:seed 99 vs 0)"),
              std::string::npos)
        << err;
  }
  {
    Image header = filmImage({0, 0, 3, 3}, {0, kSpp});
    header.metadata[kMetaCrop] = "0,0,4,3";  // not what its pixels are
    EXPECT_NE(inputErrorOf([&] { describePart("liar.exr", header); }).find("liar.exr: its pixels"),
              std::string::npos);
    header.metadata.erase(kMetaFingerprint);
    EXPECT_NE(inputErrorOf([&] {
                describePart("plain.exr", header);
              }).find("plain.exr: not a relief render part"),
              std::string::npos);
    EXPECT_NE(inputErrorOf([&] { describePart("a.png", header); }).find("a.png: not an EXR"),
              std::string::npos);
  }
  {
    // Found by fuzz_merge: a part without colour channels was merged (reading past its pixels).
    for (const std::string& dropped : {"R", "G", "B"}) {
      Image header = filmImage({0, 0, kW, kH}, {0, kSpp});
      header.channels.erase(std::find(header.channels.begin(), header.channels.end(), dropped));
      const std::string err = inputErrorOf([&] { describePart("grey.exr", header); });
      EXPECT_NE(err.find("grey.exr: no " + dropped + " channel"), std::string::npos) << err;
    }
    Image header = filmImage({0, 0, kW, kH}, {0, kSpp});
    header.channels.clear();
    EXPECT_NE(
        inputErrorOf([&] { describePart("empty.exr", header); }).find("empty.exr: no R channel"),
        std::string::npos);
  }
}

}  // namespace
}  // namespace relief

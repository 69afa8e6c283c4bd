// The Owen-scrambled Sobol sampler. What the renderer relies on: values in [0, 1); each
// pixel's first 2^m samples are a (0, m, 2)-net in the two dimensions a 2D request uses
// (every elementary interval of area 2^-m holds exactly one point), so low sample counts
// are already well stratified; every dimension alone is stratified the same way; pixels,
// seeds and dimension groups are decorrelated; and every value is a pure function of
// (pixel, index, dimension, seed), which makes renders thread-count independent.
#include "core/sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>
#include <vector>

namespace relief {
namespace {

struct PixelSeed {
  uint32_t x, y, seed;
};
const PixelSeed kPixels[] = {{0, 0, 0}, {17, 3, 0}, {1000, 999, 0}, {5, 6, 7}, {4095, 0, 123456}};

std::vector<glm::vec2> points2D(const PixelSeed& p, int dim, uint32_t first, uint32_t count) {
  std::vector<glm::vec2> pts;
  for (uint32_t i = first; i < first + count; ++i) {
    Sampler s(p.x, p.y, i, p.seed);
    pts.push_back(s.get2D(dim));
  }
  return pts;
}

// Counts, for the elementary intervals of shape 2^a × 2^(m−a), how many hold other than
// exactly one of the 2^m points; 0 for every a means a (0, m, 2)-net.
int badIntervals(const std::vector<glm::vec2>& pts, int m, int a) {
  const uint32_t nx = 1u << a, ny = 1u << (m - a);
  std::vector<int> count(size_t(nx) * ny, 0);
  for (const auto& p : pts) {
    const uint32_t ix = uint32_t(std::floor(p.x * float(nx))),
                   iy = uint32_t(std::floor(p.y * float(ny)));
    ++count[size_t(ix) * ny + iy];
  }
  int bad = 0;
  for (int c : count) bad += c != 1;
  return bad;
}

TEST(Sampler, ValuesAreInTheUnitInterval) {
  for (const auto& p : kPixels)
    for (uint32_t i = 0; i < 2048; ++i) {
      Sampler s(p.x, p.y, i, p.seed);
      for (int dim = 0; dim < 24; ++dim) {
        const float v = s.sample(dim);
        ASSERT_GE(v, 0.0f);
        ASSERT_LT(v, 1.0f) << "pixel (" << p.x << ", " << p.y << ") index " << i << " dim " << dim;
      }
    }
  // The float conversion itself never rounds up to 1.
  EXPECT_LT(toUnitFloat(0xffffffffu), 1.0f);
  EXPECT_EQ(toUnitFloat(0), 0.0f);
}

// Dimensions (0, 1) are the pixel-filter offset (group 0), (4, 5) the first bounce's BSDF
// direction (group 1). Aligned blocks [k 2^m, (k+1) 2^m) of samples are nets too.
TEST(Sampler, PowerOfTwoBlocksAreZeroMTwoNets) {
  for (const auto& p : kPixels)
    for (int dim : {0, 4, 8})
      for (int m = 1; m <= 10; ++m)
        for (uint32_t block : {0u, 1u, 3u}) {
          const auto pts = points2D(p, dim, block << m, 1u << m);
          for (int a = 0; a <= m; ++a)
            ASSERT_EQ(badIntervals(pts, m, a), 0)
                << "pixel (" << p.x << ", " << p.y << ") seed " << p.seed << ", dims (" << dim
                << ", " << dim + 1 << "), block " << block << " of 2^" << m << ", intervals 2^" << a
                << " x 2^" << m - a;
        }
}

TEST(Sampler, EveryDimensionIsStratified) {
  for (const auto& p : kPixels)
    for (int dim = 0; dim < 16; ++dim)
      for (int m : {1, 4, 7, 11}) {
        const uint32_t n = 1u << m;
        std::vector<int> count(n, 0);
        for (uint32_t i = 0; i < n; ++i)
          ++count[uint32_t(Sampler(p.x, p.y, i, p.seed).sample(dim) * float(n))];
        for (uint32_t k = 0; k < n; ++k)
          ASSERT_EQ(count[k], 1) << "dim " << dim << ", 2^" << m << " samples, interval " << k;
      }
}

TEST(Sampler, NetPropertyIsNotTrivial) {
  // A deliberately broken point set fails the check (so the check can fail): the same
  // 2^m points with one coordinate copied into the other lie on the diagonal.
  auto pts = points2D(kPixels[1], 0, 0, 64);
  for (auto& q : pts) q.y = q.x;
  int bad = 0;
  for (int a = 0; a <= 6; ++a) bad += badIntervals(pts, 6, a);
  EXPECT_GT(bad, 0);
}

TEST(Sampler, IsDeterministic) {
  for (const auto& p : kPixels)
    for (uint32_t i : {0u, 1u, 77u, 65535u}) {
      Sampler a(p.x, p.y, i, p.seed), b(p.x, p.y, i, p.seed);
      for (int dim = 0; dim < 32; ++dim) ASSERT_EQ(a.sample(dim), b.sample(dim));
      const glm::vec2 v2 = a.get2D(6);
      EXPECT_EQ(v2.x, a.sample(6));
      EXPECT_EQ(v2.y, a.sample(7));
      const glm::vec3 v3 = a.get3D(9);
      EXPECT_EQ(v3.x, a.sample(9));
      EXPECT_EQ(v3.z, a.sample(11));
      EXPECT_EQ(a.get1D(13), a.sample(13));
    }
}

// 2D and 3D requests compute each group's seed and shuffled index once: the numbers are the
// per-dimension formula's (written out here from the header's building blocks), also for
// requests that cross from one group of four into the next.
TEST(Sampler, GroupedRequestsGiveThePerDimensionNumbers) {
  auto expected = [](uint32_t x, uint32_t y, uint32_t i, uint32_t seed, int dim) {
    const uint32_t pixelSeed = hashCombine(hashCombine(hashCombine(0x5eed1234u, seed), x), y);
    const uint32_t groupSeed = hashCombine(pixelSeed, uint32_t(dim) >> 2);
    const uint32_t shuffled = nestedUniformScramble(i, groupSeed);
    const uint32_t v = sobol4(shuffled, dim & 3);
    return toUnitFloat(nestedUniformScramble(v, hashCombine(groupSeed, uint32_t(dim & 3) + 1)));
  };
  for (const auto& p : kPixels)
    for (uint32_t i : {0u, 3u, 1000u}) {
      Sampler a(p.x, p.y, i, p.seed);
      for (int dim = 0; dim < 20; ++dim) {
        EXPECT_EQ(a.get1D(dim), expected(p.x, p.y, i, p.seed, dim));
        const glm::vec2 v2 = a.get2D(dim);
        EXPECT_EQ(v2.y, expected(p.x, p.y, i, p.seed, dim + 1)) << "dim " << dim;
        const glm::vec3 v3 = a.get3D(dim);
        EXPECT_EQ(v3.x, expected(p.x, p.y, i, p.seed, dim)) << "dim " << dim;
        EXPECT_EQ(v3.z, expected(p.x, p.y, i, p.seed, dim + 2)) << "dim " << dim;
      }
    }
}

// Counts equal values between two samplers' first `n` samples in dims 0..7.
int sharedValues(const PixelSeed& a, const PixelSeed& b, uint32_t n) {
  int same = 0;
  for (uint32_t i = 0; i < n; ++i) {
    Sampler sa(a.x, a.y, i, a.seed), sb(b.x, b.y, i, b.seed);
    for (int dim = 0; dim < 8; ++dim) same += sa.sample(dim) == sb.sample(dim);
  }
  return same;
}

TEST(Sampler, PixelsAndSeedsGiveDifferentPoints) {
  // Independent scrambles of the same net share an exact 24-bit value only by rare
  // chance; a sequence reused across pixels or seeds would share all of them.
  const uint32_t n = 256;
  EXPECT_LT(sharedValues({0, 0, 0}, {1, 0, 0}, n), 8);
  EXPECT_LT(sharedValues({0, 0, 0}, {0, 1, 0}, n), 8);
  EXPECT_LT(sharedValues({3, 4, 0}, {4, 3, 0}, n), 8);  // x and y are not interchangeable
  EXPECT_LT(sharedValues({3, 4, 0}, {3, 4, 1}, n), 8);  // nor is the seed ignored
  // Neighbouring pixels' first samples differ (not the same point shifted by one pixel).
  std::set<std::pair<float, float>> firsts;
  for (uint32_t y = 0; y < 16; ++y)
    for (uint32_t x = 0; x < 16; ++x)
      firsts.insert({Sampler(x, y, 0, 0).sample(0), Sampler(x, y, 0, 0).sample(1)});
  EXPECT_EQ(firsts.size(), 256u);
}

// Pearson's statistic of `pts` on a k×k grid against the uniform distribution.
double chiSquareUniform(const std::vector<glm::vec2>& pts, int k) {
  std::vector<int> count(size_t(k) * k, 0);
  for (const auto& p : pts) ++count[size_t(int(p.x * k)) * k + int(p.y * k)];
  const double expected = double(pts.size()) / (k * k);
  double chi2 = 0;
  for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
  return chi2;
}

TEST(Sampler, DimensionGroupsAreDecorrelated) {
  // Points (dim a, dim b) with a and b in different groups: 4096 points on an 8×8 grid.
  // If the groups shared their shuffle, pairs like (0, 4) would lie on a curve and χ²
  // would be in the thousands; uniform points give χ² ≈ 63 ± 11 (63 degrees of freedom,
  // 0.1% critical value 103.4).
  const std::pair<int, int> pairs[] = {{0, 4}, {1, 5}, {0, 8}, {3, 7}, {4, 12}, {2, 9}};
  for (const auto& p : {kPixels[0], kPixels[2], kPixels[3]})
    for (const auto& [a, b] : pairs) {
      std::vector<glm::vec2> pts;
      for (uint32_t i = 0; i < 4096; ++i) {
        Sampler s(p.x, p.y, i, p.seed);
        pts.push_back({s.sample(a), s.sample(b)});
      }
      EXPECT_LT(chiSquareUniform(pts, 8), 103.4) << "dims (" << a << ", " << b << ")";
    }
}

}  // namespace
}  // namespace relief

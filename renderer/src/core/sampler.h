// Deterministic low-discrepancy sampling: Owen-scrambled Sobol, padded in groups of four
// dimensions (Burley 2020, "Practical Hash-based Owen Scrambling").
//
// Every number is a pure function of (pixel, sample index, dimension, seed), so an image
// is the same whatever the thread count or tile order. Within one group of four
// dimensions the points are a 4D Sobol (0,m,4)-net after nested uniform scrambling;
// groups are decorrelated by shuffling the sample index with a per-group hash.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>

namespace relief {

inline uint32_t hashCombine(uint32_t seed, uint32_t v) {
  // 32-bit finaliser of the "lowbias32" hash (Chris Wellons); good avalanche, cheap.
  uint32_t x = seed ^ (v + 0x9e3779b9u + (seed << 6) + (seed >> 2));
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

inline uint32_t reverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

// Laine-Karras style hash permutation acting on bit-reversed values (Vegdahl's constants).
inline uint32_t laineKarrasPermutation(uint32_t x, uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

inline uint32_t nestedUniformScramble(uint32_t x, uint32_t seed) {
  return reverseBits(laineKarrasPermutation(reverseBits(x), seed));
}

// The unscrambled Sobol sequence, dimensions 0..3 (Joe-Kuo direction numbers).
uint32_t sobol4(uint32_t index, int dim);

inline float toUnitFloat(uint32_t x) {
  // 24 bits → [0, 1) exactly representable, never 1.
  return float(x >> 8) * 0x1p-24f;
}

// Per-pixel-sample sampler. Dimensions are consumed in order; callers ask for 1D/2D/3D
// values and each request starts... at the next free dimension of the current group.
class Sampler {
 public:
  Sampler(uint32_t pixelX, uint32_t pixelY, uint32_t sampleIndex, uint32_t seed)
      : pixelSeed_(hashCombine(hashCombine(hashCombine(0x5eed1234u, seed), pixelX), pixelY)),
        sampleIndex_(sampleIndex) {}

  // Start dimension group g (each bounce uses its own groups, see the integrators).
  float get1D(int dim) { return sample(dim); }
  glm::vec2 get2D(int dim) {
    float v[2];
    samples(dim, 2, v);
    return {v[0], v[1]};
  }
  glm::vec3 get3D(int dim) {
    float v[3];
    samples(dim, 3, v);
    return {v[0], v[1], v[2]};
  }

  float sample(int dim) const {
    float v;
    samples(dim, 1, &v);
    return v;
  }

  // Dimensions dim .. dim + count − 1; within one group the group's seed and shuffled index
  // are computed once (the same values as one at a time).
  void samples(int dim, int count, float* out) const {
    uint32_t group = ~0u, groupSeed = 0, shuffled = 0;
    for (int k = 0; k < count; ++k) {
      const int d = dim + k;
      if (uint32_t(d) >> 2 != group) {
        group = uint32_t(d) >> 2;
        groupSeed = hashCombine(pixelSeed_, group);
        shuffled = nestedUniformScramble(sampleIndex_, groupSeed);
      }
      const int inGroup = d & 3;
      const uint32_t x = sobol4(shuffled, inGroup);
      out[k] = toUnitFloat(nestedUniformScramble(x, hashCombine(groupSeed, uint32_t(inGroup) + 1)));
    }
  }

 private:
  uint32_t pixelSeed_;
  uint32_t sampleIndex_;
};

// Dimension layout (groups of four): camera in group 0, then two groups per bounce.
namespace dims {
inline constexpr int kPixel = 0;  // 2D pixel-filter offset
inline constexpr int bsdf(int bounce) {
  return 4 + 8 * bounce;
}  // 3D: lobe + direction
inline constexpr int roulette(int bounce) {
  return 4 + 8 * bounce + 3;
}
inline constexpr int light(int bounce) {
  return 8 + 8 * bounce;
}  // 3D: which light + point (the point of light 0 when every light is sampled)
// 2D: the point on light i ≥ 1 (i ≤ 4) when next-event estimation samples every light; far
// above the bounces' dimensions, so that adding lights does not move any other dimension.
inline constexpr int extraLight(int bounce, int i) {
  return 65536 + 8 * bounce + 2 * (i - 1);
}
}  // namespace dims

}  // namespace relief

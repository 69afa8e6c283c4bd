// The film: per-pixel accumulators for colour, coverage and the AOVs, finished into an Image
// (image/image.h). Each pixel is written by one tile only, so no locks.
#pragma once
#include <relief/plugin.h>

#include <string>
#include <vector>

#include "image/image.h"

namespace relief {

// What one camera sample returns.
struct RadianceSample {
  Color L{0};
  float alpha = 0;  // coverage: 1 when the camera ray hit geometry
  vec3 normal{0};   // shading normal at the first hit
  float depth = 0;  // distance to the first hit (0 on escape)
  Color albedo{0};
};

// The surface a pixel's centre sees, traced once per pixel with no jitter: the same camera ray
// in every render of a scene whatever the method, seed or spp, so two renders can be asked
// whether they see the same surface there (compare/metrics.h, the geometric mismatch).
struct SurfaceSample {
  uint32_t id = 0;      // object (instance) index + 1; 0 where the ray escapes
  vec2 uv{0};           // the base surface's (u, v) at the hit (diced meshes keep the base's)
  float footprint = 0;  // the pixel's extent there in UV: max(|∂uv/∂x|, |∂uv/∂y|)
};
class Film {
 public:
  Film(int width, int height);
  void add(int x, int y, const RadianceSample& s);
  // Channels: R G B A, N.X N.Y N.Z, Z, albedo.R/G/B, variance.R/G/B (variance of the mean);
  // the renderer appends kSurfaceChannels.
  // With normalLength, one more: N.length = |Σ N| / n, which `relief merge` needs to add up
  // the normals of sample ranges exactly (N alone is the sum's direction only).
  Image finish(bool normalLength = false) const;
  int width() const { return width_; }
  int height() const { return height_; }
  uint32_t samples(int x, int y) const { return pixels_[size_t(y) * width_ + x].n; }

 private:
  struct Pixel {
    uint32_t n = 0;
    double mean[3] = {0, 0, 0}, m2[3] = {0, 0, 0};  // Welford
    double alpha = 0, depth = 0;
    double normal[3] = {0, 0, 0}, albedo[3] = {0, 0, 0};
  };
  int width_, height_;
  std::vector<Pixel> pixels_;
};

}  // namespace relief

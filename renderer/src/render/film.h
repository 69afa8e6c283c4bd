// The film: per-pixel accumulators for colour, coverage and the AOVs, and the finished
// image with named channels. Each pixel is written by one tile only, so no locks.
#pragma once
#include <relief/plugin.h>

#include <map>
#include <string>
#include <vector>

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
  uint32_t id = 0;       // object (instance) index + 1; 0 where the ray escapes
  vec2 uv{0};            // the base surface's (u, v) at the hit (diced meshes keep the base's)
  float footprint = 0;   // the pixel's extent there in UV: max(|∂uv/∂x|, |∂uv/∂y|)
};
// Their EXR channels, after the film's: "id", "uv.U", "uv.V", "footprint" (always 32-bit float).
inline const std::vector<std::string> kSurfaceChannels = {"id", "uv.U", "uv.V", "footprint"};
inline bool isSurfaceChannel(const std::string& name) {
  return name == "id" || name == "uv.U" || name == "uv.V" || name == "footprint";
}

// Pixels [x0, x1) × [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool contains(const PixelRect& r) const {
    return r.x0 >= x0 && r.y0 >= y0 && r.x1 <= x1 && r.y1 <= y1;
  }
  bool operator==(const PixelRect& o) const {
    return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
  }
};

// Float image with named channels, interleaved.
struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;
  std::vector<float> pixels;  // width·height·channels.size()
  std::map<std::string, std::string> metadata;
  // A crop of a larger frame (EXR data window inside the display window): the image's pixel
  // (0, 0) is pixel (originX, originY) of a fullWidth × fullHeight frame. 0 = it is the frame.
  int originX = 0, originY = 0, fullWidth = 0, fullHeight = 0;

  int frameWidth() const { return fullWidth > 0 ? fullWidth : width; }
  int frameHeight() const { return fullHeight > 0 ? fullHeight : height; }
  PixelRect window() const { return {originX, originY, originX + width, originY + height}; }

  int channelIndex(const std::string& name) const;
  float at(int x, int y, int c) const {
    return pixels[(size_t(y) * width + x) * channels.size() + c];
  }
  float& at(int x, int y, int c) { return pixels[(size_t(y) * width + x) * channels.size() + c]; }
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

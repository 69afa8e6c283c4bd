// An image as relief passes it around: float pixels with named channels, interleaved, its
// metadata, and its place in a larger frame: what the renderer's film finishes into, what
// image_io.h reads and writes, and what compare/ and regress/ measure.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace relief {

// The channels of the surface each pixel's centre sees (render/film.h SurfaceSample), after the
// film's: "id", "uv.U", "uv.V", "footprint" (always 32-bit float).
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

}  // namespace relief

// Small RGBA test images built from functions of the pixel (the compare tests).
#pragma once
#include <relief/plugin.h>

#include <functional>

#include "image/image.h"

namespace relief::test {

// w×h image with colour(x, y) and coverage (A) covered(x, y): 1 or 0.
inline Image makeImage(
    int w, int h, const std::function<Color(int, int)>& colour,
    const std::function<bool(int, int)>& covered = [](int, int) { return true; }) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = {"R", "G", "B", "A"};
  img.pixels.resize(size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Color c = colour(x, y);
      img.at(x, y, 0) = c.r;
      img.at(x, y, 1) = c.g;
      img.at(x, y, 2) = c.b;
      img.at(x, y, 3) = covered(x, y) ? 1.0f : 0.0f;
    }
  return img;
}

}  // namespace relief::test

#include "render/film.h"

namespace relief {

Film::Film(int width, int height)
    : width_(width), height_(height), pixels_(size_t(width) * height) {}

void Film::add(int x, int y, const RadianceSample& s) {
  Pixel& p = pixels_[size_t(y) * width_ + x];
  ++p.n;
  const double inv = 1.0 / p.n;
  for (int c = 0; c < 3; ++c) {
    const double v = s.L[c];
    const double delta = v - p.mean[c];
    p.mean[c] += delta * inv;
    p.m2[c] += delta * (v - p.mean[c]);
    p.normal[c] += s.normal[c];
    p.albedo[c] += s.albedo[c];
  }
  p.alpha += s.alpha;
  p.depth += s.depth;
}

Image Film::finish(bool normalLength) const {
  Image img;
  img.width = width_;
  img.height = height_;
  img.channels = {"R",        "G",          "B",          "A",         "N.X",
                  "N.Y",      "N.Z",        "Z",          "albedo.R",  "albedo.G",
                  "albedo.B", "variance.R", "variance.G", "variance.B"};
  if (normalLength) img.channels.push_back("N.length");
  const size_t nc = img.channels.size();
  img.pixels.assign(size_t(width_) * height_ * nc, 0.0f);
  for (size_t i = 0; i < pixels_.size(); ++i) {
    const Pixel& p = pixels_[i];
    float* out = &img.pixels[i * nc];
    if (p.n == 0) continue;
    const double inv = 1.0 / p.n;
    for (int c = 0; c < 3; ++c) {
      out[c] = float(p.mean[c]);
      out[8 + c] = float(p.albedo[c] * inv);
      // Variance of the mean: sample variance / n.
      out[11 + c] = p.n > 1 ? float(p.m2[c] / (p.n - 1) * inv) : 0.0f;
    }
    out[3] = float(p.alpha * inv);
    double nl = 0;
    for (int c = 0; c < 3; ++c) nl += p.normal[c] * p.normal[c];
    if (normalLength) out[14] = float(std::sqrt(nl) * inv);
    nl = nl > 0 ? 1.0 / std::sqrt(nl) : 0.0;
    for (int c = 0; c < 3; ++c) out[4 + c] = float(p.normal[c] * nl);
    // Depth averaged over the samples that hit.
    out[7] = p.alpha > 0 ? float(p.depth / p.alpha) : 0.0f;
  }
  return img;
}

}  // namespace relief

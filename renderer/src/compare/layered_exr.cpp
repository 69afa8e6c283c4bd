#include "compare/layered_exr.h"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "image/image_io.h"

namespace relief {

namespace {

void checkLayers(const std::vector<ExrLayer>& layers) {
  if (layers.empty()) throw std::invalid_argument("layered EXR: no layer");
  const Image& first = *layers.front().image;
  std::set<std::string> names;
  for (const ExrLayer& layer : layers) {
    if (layer.name.empty() || layer.name.find('.') != std::string::npos)
      throw std::invalid_argument("layered EXR: bad layer name '" + layer.name + "'");
    if (!names.insert(layer.name).second)
      throw std::invalid_argument("layered EXR: two layers are named '" + layer.name + "'");
    const Image& img = *layer.image;
    if (img.width != first.width || img.height != first.height || img.originX != first.originX ||
        img.originY != first.originY || img.frameWidth() != first.frameWidth() ||
        img.frameHeight() != first.frameHeight())
      throw std::invalid_argument("layered EXR: layer '" + layer.name +
                                  "' differs in size or window from '" + layers.front().name + "'");
  }
}

// The channel names: each layer's channels under its name.
std::vector<std::string> layerChannels(const std::vector<ExrLayer>& layers) {
  std::vector<std::string> channels;
  for (const ExrLayer& layer : layers)
    for (const std::string& c : layer.image->channels) channels.push_back(layer.name + "." + c);
  return channels;
}

// Rows [y0, y1) of every layer side by side, interleaved as the file stores them.
void interleaveRows(const std::vector<ExrLayer>& layers, size_t total, int y0, int y1,
                    std::vector<float>* out) {
  const size_t width = size_t(layers.front().image->width);
  out->assign(size_t(y1 - y0) * width * total, 0.0f);
  size_t offset = 0;
  for (const ExrLayer& layer : layers) {
    const size_t nc = layer.image->channels.size();
    const float* in = layer.image->pixels.data() + size_t(y0) * width * nc;
    for (size_t p = 0; p < size_t(y1 - y0) * width; ++p)
      for (size_t c = 0; c < nc; ++c) (*out)[p * total + offset + c] = in[p * nc + c];
    offset += nc;
  }
}

}  // namespace

void writeLayeredExr(const std::vector<ExrLayer>& layers, const std::string& path) {
  checkLayers(layers);
  const std::vector<std::string> channels = layerChannels(layers);
  const Image& first = *layers.front().image;
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
    OIIO::ImageSpec spec(first.width, first.height, int(channels.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = channels;
    spec.x = first.originX;
    spec.y = first.originY;
    spec.full_x = spec.full_y = 0;
    spec.full_width = first.frameWidth();
    spec.full_height = first.frameHeight();
    spec.attribute("compression", "zip");
    if (!out.open(name, spec)) return false;
    // A band of rows at a time: the whole frame interleaved would be a second copy of every
    // render (about 1 GB for seven methods at 1920×1080).
    constexpr int kBand = 64;
    std::vector<float> band;
    for (int y = 0; y < first.height; y += kBand) {
      const int y1 = std::min(first.height, y + kBand);
      interleaveRows(layers, channels.size(), y, y1, &band);
      if (!out.write_scanlines(first.originY + y, first.originY + y1, 0, OIIO::TypeDesc::FLOAT,
                               band.data()))
        return false;
    }
    return out.close();
  });
}

}  // namespace relief

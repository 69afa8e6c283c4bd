#include "compare/layered_exr.h"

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

// Every layer's pixels side by side in one interleaved buffer, with the channel names.
std::vector<float> interleave(const std::vector<ExrLayer>& layers,
                              std::vector<std::string>* channels) {
  size_t total = 0;
  for (const ExrLayer& layer : layers) {
    for (const std::string& c : layer.image->channels) channels->push_back(layer.name + "." + c);
    total += layer.image->channels.size();
  }
  const size_t pixels = size_t(layers.front().image->width) * layers.front().image->height;
  std::vector<float> out(pixels * total);
  size_t offset = 0;
  for (const ExrLayer& layer : layers) {
    const size_t nc = layer.image->channels.size();
    for (size_t p = 0; p < pixels; ++p)
      for (size_t c = 0; c < nc; ++c) out[p * total + offset + c] = layer.image->pixels[p * nc + c];
    offset += nc;
  }
  return out;
}

}  // namespace

void writeLayeredExr(const std::vector<ExrLayer>& layers, const std::string& path) {
  checkLayers(layers);
  std::vector<std::string> channels;
  const std::vector<float> pixels = interleave(layers, &channels);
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
    return out.open(name, spec) && out.write_image(OIIO::TypeDesc::FLOAT, pixels.data()) &&
           out.close();
  });
}

}  // namespace relief

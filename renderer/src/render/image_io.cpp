#include "render/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "core/error.h"

namespace fs = std::filesystem;

namespace relief {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(path + ": folder '" + dir.string() + "' does not exist");
  char host[64] = "";
  gethostname(host, sizeof host - 1);
  std::random_device random;
  const fs::path tmp =
      dir / ("." + target.stem().string() + ".tmp-" + host + "-" + std::to_string(getpid()) + "-" +
             std::to_string(random()) + target.extension().string());
  try {
    write(tmp.string());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path + ": cannot replace the file: " + ec.message());
  }
}

void writeImage(const Image& image, const std::string& path, const WriteOptions& options) {
  const std::string ext = lowerExtension(path);
  const bool hdr = ext == ".exr";
  const bool ldr = ext == ".png" || ext == ".jpg" || ext == ".jpeg";
  if (!hdr && !ldr)
    throw InputError(path + ": unknown output format '" + ext + "' (use .exr, .png or .jpg)");
  writeAtomically(path, [&](const std::string& tmp) {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(tmp);
    if (!out) throw InputError(path + ": cannot create an image writer: " + OIIO::geterror());
    const int w = image.width, h = image.height;
    const size_t nc = image.channels.size();
    if (hdr) {
      OIIO::ImageSpec spec(w, h, int(nc),
                           options.halfFloat ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
      spec.channelnames = image.channels;
      // Ids and UVs stay 32-bit: a half float holds integers only to 2048 and u = 4 to 1/256.
      if (options.halfFloat)
        for (const std::string& name : image.channels)
          spec.channelformats.push_back(isSurfaceChannel(name) ? OIIO::TypeDesc::FLOAT
                                                               : OIIO::TypeDesc::HALF);
      spec.x = image.originX;
      spec.y = image.originY;
      spec.full_x = spec.full_y = 0;
      spec.full_width = image.frameWidth();
      spec.full_height = image.frameHeight();
      spec.alpha_channel = image.channelIndex("A");
      spec.z_channel = image.channelIndex("Z");
      spec.attribute("compression", "zip");
      for (const auto& [k, v] : image.metadata) spec.attribute(k, v);
      if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()))
        throw InputError(path + ": cannot write: " + out->geterror());
    } else {
      const int r = std::max(0, image.channelIndex("R"));
      const int g = image.channelIndex("G") >= 0 ? image.channelIndex("G") : r;
      const int b = image.channelIndex("B") >= 0 ? image.channelIndex("B") : r;
      std::vector<unsigned char> rgb(size_t(w) * h * 3);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int src[3] = {r, g, b};
          for (int c = 0; c < 3; ++c) {
            const float v = linearToSrgb(image.at(x, y, src[c]));
            rgb[(size_t(y) * w + x) * 3 + c] =
                (unsigned char)std::clamp(int(v * 255.0f + 0.5f), 0, 255);
          }
        }
      OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
      spec.attribute("oiio:ColorSpace", "sRGB");
      for (const auto& [k, v] : image.metadata) spec.attribute(k, v);
      if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, rgb.data()))
        throw InputError(path + ": cannot write: " + out->geterror());
    }
    if (!out->close()) throw InputError(path + ": cannot write: " + out->geterror());
  });
}

namespace {

// Size, window, channels and metadata of `spec` (no pixels).
Image imageFromSpec(const OIIO::ImageSpec& spec) {
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.channelnames;
  // Only a true crop records its frame, so whole images stay as they always were.
  if (spec.x != spec.full_x || spec.y != spec.full_y || spec.width != spec.full_width ||
      spec.height != spec.full_height) {
    img.originX = spec.x - spec.full_x;
    img.originY = spec.y - spec.full_y;
    img.fullWidth = spec.full_width;
    img.fullHeight = spec.full_height;
  }
  for (const auto& p : spec.extra_attribs) img.metadata[p.name().string()] = p.get_string();
  return img;
}

}  // namespace

Image readImage(const std::string& path) {
  OIIO::ImageBuf buf(path);
  if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw InputError(path + ": cannot read image: " + buf.geterror());
  const OIIO::ImageSpec& spec = buf.spec();
  Image img = imageFromSpec(spec);
  img.pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
  // The ROI is in the file's pixel coordinates, i.e. from the data window's corner.
  buf.get_pixels(
      OIIO::ROI(spec.x, spec.x + spec.width, spec.y, spec.y + spec.height, 0, 1, 0, spec.nchannels),
      OIIO::TypeDesc::FLOAT, img.pixels.data());
  return img;
}

Image readImageHeader(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path + ": cannot read image: " + OIIO::geterror());
  return imageFromSpec(in->spec());
}

}  // namespace relief

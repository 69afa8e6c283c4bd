#include "image/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace relief {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void writeEncodedImage(
    const std::string& path,
    const std::function<bool(OIIO::ImageOutput& out, const std::string& name)>& encode) {
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(path);
  if (!out) throw InputError(path + ": cannot create an image writer: " + OIIO::geterror());
  if (out->supports("ioproxy")) {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput memory(bytes);
    if (!out->set_ioproxy(&memory) || !encode(*out, path))
      throw WriteError(path + ": cannot encode the image: " + out->geterror());
    out.reset();  // the encoder is done with `bytes`
    writeFileAtomically(path, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
    return;
  }
  // No IOProxy: the library writes a temporary file, which must read back whole before it
  // replaces anything (the library may not report a short write).
  const fs::path target(path);
  requireOutputFolder(path);
  std::error_code ec;
  const std::string tmp = temporaryNameBeside(path);
  auto fail = [&](const std::string& why) {
    fs::remove(tmp, ec);
    throw WriteError(path + ": cannot write (" + why +
                     "); the existing file, if any, is unchanged");
  };
  std::unique_ptr<OIIO::ImageOutput> file = OIIO::ImageOutput::create(tmp);
  if (!file || !encode(*file, tmp)) fail(file ? file->geterror() : OIIO::geterror());
  file.reset();
  {
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(tmp);
    std::vector<float> pixels;
    if (in) pixels.resize(in->spec().image_pixels() * size_t(in->spec().nchannels));
    if (!in || !in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeFloat, pixels.data()))
      fail("it does not read back whole: " + (in ? in->geterror() : OIIO::geterror()));
  }
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(std::string("cannot reopen it: ") + std::strerror(errno));
  const bool synced = ::fsync(fd) == 0 || errno == EINVAL;
  if (::close(fd) != 0 || !synced) fail(std::string("fsync: ") + std::strerror(errno));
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
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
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
      if (!out.open(name, spec) || !out.write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()))
        return false;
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
      if (!out.open(name, spec) || !out.write_image(OIIO::TypeDesc::UINT8, rgb.data()))
        return false;
    }
    return out.close();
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

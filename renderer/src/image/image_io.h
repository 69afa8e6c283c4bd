// Writing and reading images with OpenImageIO. Images are encoded in memory and written with
// writeFileAtomically (core/atomic_file.h): a temporary file in the same folder, every write
// checked, renamed into place only when complete, so an existing output is never damaged.
#pragma once
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <functional>
#include <string>

#include "image/image.h"

namespace relief {

struct WriteOptions {
  bool halfFloat = false;  // EXR: half instead of float
};

// The extension picks the format: .exr (all channels, linear), .png/.jpg (RGB, sRGB, 8-bit),
// .hdr/.tif as OpenImageIO writes them. Throws InputError for an unknown extension or an
// unwritable folder. EXR keeps a crop's place in its frame as the data window.
void writeImage(const Image& image, const std::string& path, const WriteOptions& options = {});

// Reads any image OpenImageIO can; channel names as stored. An EXR whose data window is a
// crop of its display window comes back as the crop, with
// Image::originX/originY/fullWidth/fullHeight.
Image readImage(const std::string& path);
// The same without the pixels (Image::pixels empty): size, window, channels, metadata.
Image readImageHeader(const std::string& path);

// ".exr" for "a/B.EXR": the extension, lower-cased.
std::string lowerExtension(const std::string& path);

// Every image writer's last step. `encode(out, name)` opens `out` as `name` (with the spec it
// wants), writes the pixels and closes it, returning false on failure (out->geterror() says
// why). The format comes from `path`'s extension. The encoder writes into memory (OpenImageIO's
// IOProxy) and the bytes go through writeFileAtomically; a format without IOProxy support is
// written to a temporary file, read back in full to prove it complete, then renamed. Throws
// InputError for an unknown format or a missing folder, WriteError when writing fails (the
// existing file unchanged, no temporary file left).
void writeEncodedImage(
    const std::string& path,
    const std::function<bool(OIIO::ImageOutput& out, const std::string& name)>& encode);

inline float linearToSrgb(float v) {
  v = v <= 0 ? 0 : v;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}

}  // namespace relief

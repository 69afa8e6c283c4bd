// Writing and reading images with OpenImageIO. Writes go to a temporary file in the same
// folder and are renamed into place, so an existing output is never left half-written.
#pragma once
#include <cmath>
#include <functional>
#include <string>

#include "render/film.h"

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

// Writes `write(tmpPath)` then renames tmpPath to `path` (same folder, keeps the extension).
// The temporary name carries the host, the pid and a random number, so processes on several
// machines writing into one shared folder never share one.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

inline float linearToSrgb(float v) {
  v = v <= 0 ? 0 : v;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}

}  // namespace relief

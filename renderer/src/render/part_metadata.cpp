#include "render/part_metadata.h"

#include <cstdio>
#include <fstream>
#include <iterator>

#include "core/error.h"
#include "core/format.h"
#include "core/hash.h"
#include "image/image_io.h"

namespace relief {

namespace {

// Strict non-negative integer (no sign, no spaces, no trailing text).
bool parseInt(const std::string& s, size_t* pos, int* out) {
  const size_t start = *pos;
  long long v = 0;
  while (*pos < s.size() && s[*pos] >= '0' && s[*pos] <= '9') {
    v = v * 10 + (s[*pos] - '0');
    if (v > 1000000000) return false;
    ++*pos;
  }
  *out = int(v);
  return *pos > start;
}

bool parseIntList(const std::string& s, char sep, int count, int* out) {
  size_t pos = 0;
  for (int i = 0; i < count; ++i) {
    if (i > 0 && (pos >= s.size() || s[pos++] != sep)) return false;
    if (!parseInt(s, &pos, &out[i])) return false;
  }
  return pos == s.size();
}

int positiveMeta(const std::string& file, const Image& header, const char* key) {
  const std::string* v = findMetadata(header, key);
  int n = 0;
  if (!v || !parseIntList(*v, ',', 1, &n) || n < 1)
    throw InputError(
        file + ": " +
        (v ? "bad " + std::string(key) + " '" + *v + "'" : "no " + std::string(key) + " metadata") +
        " (not an EXR written by relief render?)");
  return n;
}

}  // namespace

const std::string* findMetadata(const Image& image, const char* key) {
  const auto it = image.metadata.find(key);
  return it == image.metadata.end() ? nullptr : &it->second;
}

bool parseCrop(const std::string& text, PixelRect* crop) {
  int v[4];
  if (!parseIntList(text, ',', 4, v)) return false;
  *crop = {v[0], v[1], v[2], v[3]};
  return true;
}

bool parseSampleRange(const std::string& text, SampleRange* range) {
  int v[2];
  if (!parseIntList(text, ':', 2, v)) return false;
  *range = {v[0], v[1]};
  return true;
}

std::string formatCrop(const PixelRect& c) {
  return std::to_string(c.x0) + "," + std::to_string(c.y0) + "," + std::to_string(c.x1) + "," +
         std::to_string(c.y1);
}

std::string formatSampleRange(const SampleRange& r) {
  return std::to_string(r.begin) + ":" + std::to_string(r.end);
}

std::string renderFingerprint(const Scene& scene) {
  const RenderSettings& r = scene.render;
  std::string text = std::string("relief ") + RELIEF_VERSION + "\n";
  std::ifstream in(scene.path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // A scene built in memory (a study's variant) has no file: its name stands in.
  text += "scene " + (in ? hex64(fnv1a64(bytes)) : scene.path) + "\n";
  text += "size " + std::to_string(r.width) + "x" + std::to_string(r.height) + "\n";
  text += "spp " + std::to_string(r.spp) + "\nseed " + std::to_string(r.seed) + "\n";
  text += "integrator " + r.integrator + "\nmax_depth " + std::to_string(r.maxDepth) + "\n";
  text += "filter " + r.filter + " " + exactNumber(r.filterRadius) + "\n";
  text += std::string("relief ") + reliefMethodName(r.relief) + "\n";
  text += "dicing " + exactNumber(r.dicingRate) + " " + exactNumber(r.hybridDicingRate) + "\n";
  text += "shadow_terminator " + std::to_string(int(r.shadowTerminator)) + "\n";
  return hex64(fnv1a64(text));
}

void setRenderMetadata(Image& image, const Scene& scene) {
  image.metadata[kMetaScene] = scene.path;
  image.metadata[kMetaSpp] = std::to_string(scene.render.spp);
  image.metadata[kMetaSeed] = std::to_string(scene.render.seed);
  image.metadata[kMetaIntegrator] = scene.render.integrator;
  image.metadata[kMetaRelief] = reliefMethodName(scene.render.relief);
  image.metadata[kMetaFullWidth] = std::to_string(scene.render.width);
  image.metadata[kMetaFullHeight] = std::to_string(scene.render.height);
  image.metadata[kMetaFingerprint] = renderFingerprint(scene);
}

void setPartMetadata(Image& image, const PixelRect& crop, const SampleRange& samples) {
  image.metadata[kMetaCrop] = formatCrop(crop);
  image.metadata[kMetaSamples] = formatSampleRange(samples);
}

PartInfo describePart(const std::string& file, const Image& header) {
  if (lowerExtension(file) != ".exr")
    throw InputError(file +
                     ": not an EXR (relief merge takes the .exr files of relief render, e.g. "
                     "with --crop or --samples)");
  if (!findMetadata(header, kMetaFingerprint))
    throw InputError(file + ": not a relief render part (no " + std::string(kMetaFingerprint) +
                     " metadata; parts come from relief render ... -o PART.exr)");
  if (const std::string* p = findMetadata(header, kMetaPartial); p && *p == "1")
    throw InputError(file + ": the render was interrupted or the merge incomplete (" +
                     std::string(kMetaPartial) + "); render that part again");
  for (const char* c : {"R", "G", "B"})
    if (header.channelIndex(c) < 0)
      throw InputError(file + ": no " + c + " channel (not an image relief render wrote)");
  PartInfo part;
  part.file = file;
  part.header = header;
  part.fingerprint = *findMetadata(header, kMetaFingerprint);
  part.fullWidth = positiveMeta(file, header, kMetaFullWidth);
  part.fullHeight = positiveMeta(file, header, kMetaFullHeight);
  part.spp = positiveMeta(file, header, kMetaSpp);
  const PixelRect frame{0, 0, part.fullWidth, part.fullHeight};
  part.crop = frame;
  part.samples = {0, part.spp};
  if (const std::string* c = findMetadata(header, kMetaCrop)) {
    if (!parseCrop(*c, &part.crop) || part.crop.empty() || !frame.contains(part.crop))
      throw InputError(file + ": bad " + std::string(kMetaCrop) + " '" + *c + "' for a " +
                       std::to_string(part.fullWidth) + "x" + std::to_string(part.fullHeight) +
                       " frame");
  }
  if (const std::string* s = findMetadata(header, kMetaSamples)) {
    if (!parseSampleRange(*s, &part.samples) || part.samples.begin >= part.samples.end ||
        part.samples.end > part.spp)
      throw InputError(file + ": bad " + std::string(kMetaSamples) + " '" + *s + "' for " +
                       std::to_string(part.spp) + " spp");
  }
  if (!(header.window() == part.crop) || header.frameWidth() != part.fullWidth ||
      header.frameHeight() != part.fullHeight)
    throw InputError(file + ": its pixels (" + formatCrop(header.window()) + " of " +
                     std::to_string(header.frameWidth()) + "x" +
                     std::to_string(header.frameHeight()) + ") are not the crop " +
                     formatCrop(part.crop) + " of " + std::to_string(part.fullWidth) + "x" +
                     std::to_string(part.fullHeight) + " its metadata describes");
  return part;
}

}  // namespace relief

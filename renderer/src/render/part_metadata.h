// What a render's EXR says about itself, and what makes it a part of a render: the metadata
// `relief render` writes and `relief merge` (shard/partial_image.h) reads.
//
// `relief render --crop X0,Y0,X1,Y1 --samples A:B` writes a part: the EXR of the crop (its
// data window inside the full frame) holding sample indices [A, B) of each pixel, with the
// metadata below. It lives beside the renderer, below the merge, so that both the render job
// (render/render_job.h) that writes parts and the merge that reads them reach it.
#pragma once
#include <string>

#include "render/film.h"
#include "scene/scene.h"

namespace relief {

// Metadata, as EXR string attributes. Every render from `relief render` carries the first
// group; a part adds crop and samples. The merged image carries the first group only.
inline constexpr char kMetaScene[] = "relief:scene";
inline constexpr char kMetaSpp[] = "relief:spp";
inline constexpr char kMetaSeed[] = "relief:seed";
inline constexpr char kMetaIntegrator[] = "relief:integrator";
inline constexpr char kMetaRelief[] = "relief:relief";
inline constexpr char kMetaFullWidth[] = "relief:full_width";
inline constexpr char kMetaFullHeight[] = "relief:full_height";
inline constexpr char kMetaFingerprint[] = "relief:fingerprint";
inline constexpr char kMetaCrop[] = "relief:crop";        // "X0,Y0,X1,Y1", half-open
inline constexpr char kMetaSamples[] = "relief:samples";  // "A:B", half-open
inline constexpr char kMetaPartial[] = "relief:partial";  // "1": interrupted or incomplete
inline constexpr char kMetaMissing[] = "relief:missing";  // what an incomplete merge lacks

// The channel only parts carry (Film::finish's normalLength); a merge drops it.
inline constexpr char kNormalLengthChannel[] = "N.length";

struct SampleRange {
  int begin = 0, end = 0;  // sample indices [begin, end)
  int count() const { return end - begin; }
};

// "X0,Y0,X1,Y1" and "A:B"; false when malformed (no range checks).
bool parseCrop(const std::string& text, PixelRect* crop);
bool parseSampleRange(const std::string& text, SampleRange* range);
std::string formatCrop(const PixelRect& crop);
std::string formatSampleRange(const SampleRange& range);

// A hash (16 hex digits) of everything that decides the pixels: relief's version, the scene
// file's bytes (not the files it refers to, and not its path, so the same scene copied to
// another machine still matches) and the effective render settings.
std::string renderFingerprint(const Scene& scene);
// The first metadata group, for a render of `scene` in one go.
void setRenderMetadata(Image& image, const Scene& scene);
// Marks `image` as the part `crop` × `samples` of that render.
void setPartMetadata(Image& image, const PixelRect& crop, const SampleRange& samples);

// A part as its file describes it (from the header alone).
struct PartInfo {
  std::string file;
  Image header;  // readImageHeader: size, window, channels, metadata (no pixels)
  int fullWidth = 0, fullHeight = 0, spp = 0;
  PixelRect crop;       // the whole frame for a render in one go
  SampleRange samples;  // [0, spp) for a render in one go
  std::string fingerprint;
};

// Reads and checks the metadata of `header` (read from `file`). Throws InputError naming the
// file when it is not an EXR written by relief render, was interrupted, or contradicts itself.
PartInfo describePart(const std::string& file, const Image& header);

// The value of metadata `key` in `image`, or null when it has none.
const std::string* findMetadata(const Image& image, const char* key);

}  // namespace relief

// Parts of one render and how `relief merge` puts them back together.
//
// `relief render --crop X0,Y0,X1,Y1 --samples A:B` writes a part: the EXR of the crop (its
// data window inside the full frame) holding sample indices [A, B) of each pixel, with the
// metadata below. Because a pixel's samples depend only on (pixel, index, seed), parts that
// tile the frame merge into exactly the pixels of a one-machine render, and parts that split
// the samples merge into it within float rounding: per-part means and M2s are combined with
// Chan et al.'s formula.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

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

// ---------------------------------------------------------------------------------------
// The statistics of one channel over n samples, and their combination.

struct SampleStats {
  double n = 0;     // number of samples
  double mean = 0;  // their mean
  double m2 = 0;    // Σ (x − mean)²
};

// Chan, Golub, LeVeque 1979 (the pairwise update): n = na + nb, δ = mb − ma,
// mean = ma + δ·nb/n, M2 = M2a + M2b + δ²·na·nb/n. Either side may be empty.
SampleStats combine(const SampleStats& a, const SampleStats& b);
// From what the film writes, the variance of the mean v = M2 / (n − 1) / n: M2 = v·n·(n − 1).
// For n = 1 that is 0, which is right: one sample has no spread (the film writes v = 0).
SampleStats statsFromMeanVariance(double n, double mean, double varianceOfMean);
// M2 / (n − 1) / n, as the film computes it; 0 for n < 2.
double varianceOfMean(const SampleStats& s);

// ---------------------------------------------------------------------------------------
// Merging.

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

struct MergePlan {
  int width = 0, height = 0, spp = 0;
  std::vector<std::string> channels;  // of the merged image (without N.length)
  std::map<std::string, std::string> metadata;
  // What no part covers, as "crop X0,Y0,X1,Y1 samples A:B" (coalesced into rectangles).
  std::vector<std::string> missing;
};

// Checks that the parts belong to one render (same fingerprint and channels) and that no two
// hold the same samples of a pixel; lists what is missing. Throws InputError naming the two
// files for incompatible or overlapping parts.
MergePlan planMerge(const std::vector<PartInfo>& parts);

// Merges the parts; `load(i)` returns the pixels of parts[i] (called once each, one at a
// time, so only one part is in memory). A pixel held by one part is copied bit for bit; one
// split into sample ranges is combined in sample order (whatever order the parts come in):
// colour by combine() (variance from the combined M2), A and albedo (and any other channel) as
// sample-count-weighted means, Z weighted by count·A (it is the mean depth of the hits), N as
// the direction of Σ count·N.length·N. Pixels nobody holds stay 0. Throws InputError when the
// plan lists missing pieces, unless allowIncomplete (then the image is marked relief:partial
// and relief:missing).
Image mergeParts(const std::vector<PartInfo>& parts, const std::function<Image(size_t)>& load,
                 bool allowIncomplete);

}  // namespace relief

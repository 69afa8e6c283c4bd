// Error measures between a method's render and the reference (true displacement), and the
// colour map the comparison still draws them with. Besides the usual whole-image numbers, the
// coverage ("A") masks split the error into silhouette failures (bump and normal mapping keep
// the base surface's outline) and shading failures inside the surfaces.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "image/image.h"

namespace relief {

struct ImageErrors {
  // Over R, G, B of every pixel, on the linear values as rendered.
  double rmse = 0;
  // Relative MSE as in pbrt / Rousselle et al.: mean over pixels and channels of
  // (t − r)² / (r² + 0.01); the 0.01 keeps dark pixels from dominating.
  double relmse = 0;
  // 10·log10(1 / MSE) with the linear values clamped to [0,1] (peak 1). Identical images would
  // give +inf, which JSON cannot hold, so it is capped at kPsnrCap.
  double psnr = 0;
  double flip = 0;  // mean LDR-FLIP at the default 67 pixels per degree
  // Geometric mismatch (geometricMismatch below): a pixel whose visible surface differs from
  // the reference's — against the background (coverage, A >= 0.5), another object, or the same
  // object at a base-surface point farther away than the pixel's footprint. Outlines against
  // the sky, against the floor, and tiles hiding each other at grazing views alike.
  int64_t silhouettePixels = 0;  // mismatched pixels
  // |seen in both and not mismatched| / |seen in either| (seen: the centre ray hits, or
  // without surface channels A >= 0.5); 1 if both are empty.
  double silhouetteIou = 1;
  // The same against the background only (coverage alone), as relief measured before 0.2.
  int64_t coveragePixels = 0;
  double coverageIou = 1;
  // RMSE over R, G, B of the interior pixels only: farther than the margin (Chebyshev distance)
  // from every outline of either image (coverage or object changes between neighbours) and from
  // every mismatched pixel. Uncovered background far from any outline counts as interior too.
  // 0 when there is none.
  double interiorRmse = 0;
  int64_t interiorPixels = 0;
  // Failure counts. A black pixel is covered in both images, lit in the reference (luminance
  // >= kLitLuminance) and black in the test (luminance < kBlackLuminance): the classic
  // bump-mapping artefact where a shading normal faces away from the viewer. A NaN pixel has a
  // non-finite R, G or B in the test image.
  int64_t blackPixels = 0;
  int64_t nanPixels = 0;
  // Mean luminance of the test over that of the reference (1 = same energy; finite pixels).
  double energy = 1;
};

constexpr double kLitLuminance = 0.02, kBlackLuminance = 0.002;

constexpr double kPsnrCap = 100.0;  // dB

// Throws std::invalid_argument when the sizes differ or R, G or B is missing.
ImageErrors compareImages(const Image& reference, const Image& test, int silhouetteMargin = 2);

// Pixels whose coverage, or the object their centre sees ("id"), differs from a 4-neighbour's,
// on both sides of the outline (row-major, width·height).
std::vector<uint8_t> coverageBoundary(const Image& image);

// 1 where the two renders see different surfaces. When both carry the renderer's
// kSurfaceChannels: their centre rays hit different objects (or one hits nothing), or the same
// object at base-surface points more than max(footprint_r, footprint_t) apart in UV. Both
// renders trace the same centre ray, so this compares geometry, not noise: renders that differ
// only in seed or spp have none. Without those channels it is the coverage (A >= 0.5)
// difference alone.
std::vector<uint8_t> geometricMismatch(const Image& reference, const Image& test);

// Per pixel: 0 no geometric mismatch, else 1 seen in the reference only, 2 in the test only,
// 3 both see a surface but not the same one (the colours of compare.png's mismatch row).
std::vector<uint8_t> mismatchClasses(const Image& reference, const Image& test);

// The interior mask compareImages measures interiorRmse over (1 = interior).
std::vector<uint8_t> interiorMask(const Image& reference, const Image& test, int silhouetteMargin);

// Per-pixel mean |t − r| over R, G, B (row-major). Throws like compareImages.
std::vector<float> absoluteError(const Image& reference, const Image& test);

// Magma (matplotlib's perceptually uniform map, black → purple → orange → pale yellow) at
// t in [0,1], clamped; as display (sRGB-encoded) values.
std::array<float, 3> magma(float t);

// A w×h RGB image of `values` (row-major, w·h) coloured with magma, 0 → black end, vmax and
// above → yellow end; NaN shows as the top colour so it cannot hide. The values are display
// colours, ready to paste into an 8-bit image; they are not linear radiance (writeImage would
// sRGB-encode them a second time). Throws std::invalid_argument for a size mismatch or vmax <= 0.
Image errorHeatmap(const std::vector<float>& values, int w, int h, float vmax);

// The colour bar for errorHeatmap: vertical (vmax at the top) when h >= w, else horizontal (vmax
// at the right). vmax only labels the bar (metadata "relief:colorbar_max"): the colours run over
// the whole map either way.
Image colorBar(int w, int h, float vmax);

}  // namespace relief

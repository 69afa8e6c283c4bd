// ꟻLIP, the perceptual image difference of Andersson et al., "FLIP: A Difference Evaluator for
// Alternating Images" (HPG 2020), written from the paper. The relief compare scores bump and
// normal mapping against true displacement with it because it weighs what an observer flipping
// between the two renders would notice (edges, points, colour shifts) rather than raw energy.
//
// LDR-FLIP takes the renders' linear RGB, clamps it to [0,1] (what an sRGB display shows; sRGB
// encode/decode cancels, so the paper's sRGB input is the same thing) and compares at `ppd`
// pixels per degree of visual angle. The default, 67, is the paper's: a 0.7 m wide 3840-pixel
// monitor seen from 0.7 m. HDR-FLIP (Andersson et al., "Visualizing Errors in Rendered High
// Dynamic Range Images", Eurographics 2021) tone-maps both images with the ACES fit at a range
// of exposures picked from the reference and keeps the per-pixel maximum of the LDR-FLIPs.
#pragma once
#include <vector>

#include "image/image.h"

namespace relief {

struct FlipResult {
  std::vector<float> map;  // width·height values in [0,1], row-major; 0 = indistinguishable
  int width = 0, height = 0;
  float mean = 0;  // the paper's pooled score
};

// LDR-FLIP of `test` against `reference` (channels R, G, B; other channels are ignored). NaNs
// count as 0. Throws std::invalid_argument when the sizes differ, a channel is missing or
// ppd is not positive.
FlipResult flip(const Image& reference, const Image& test, float ppd = 67.0f);

// The exposures HDR-FLIP visits, in stops (the image is scaled by 2^exposure before the tone
// mapper). start: the reference's brightest luminance maps to 0.85 after tone mapping; stop:
// its median luminance does. The median is taken over pixels with non-zero luminance, because a
// render on a black background would otherwise have median 0 and an infinite stop; a black
// reference gives the single exposure 0. count = 1 when start == stop, else
// max(2, ceil(stop − start)), as in the paper.
struct ExposureRange {
  float start = 0, stop = 0;
  int count = 1;
};
ExposureRange hdrFlipExposureRange(const Image& reference);

// The ACES filmic curve fit (Narkowicz 2016) with the 0.6 pre-exposure the HDR-FLIP paper folds
// into its coefficients; clamped to [0,1]. Negative input counts as 0.
float acesToneMap(float linear);

struct HdrFlipResult : FlipResult {
  ExposureRange exposures;
};

// HDR-FLIP over hdrFlipExposureRange(reference), or over the given range.
HdrFlipResult hdrFlip(const Image& reference, const Image& test, float ppd = 67.0f);
HdrFlipResult hdrFlip(const Image& reference, const Image& test, float ppd,
                      const ExposureRange& range);

}  // namespace relief

// How `relief merge` puts the parts of one render (render/part_metadata.h) back together.
//
// Because a pixel's samples depend only on (pixel, index, seed), parts that tile the frame
// merge into exactly the pixels of a one-machine render, and parts that split the samples
// merge into it within float rounding: per-part means and M2s are combined with Chan et al.'s
// formula.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "render/part_metadata.h"

namespace relief {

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

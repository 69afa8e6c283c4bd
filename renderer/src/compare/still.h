// The comparison still: methods side by side (labelled with name, time and error), a row of
// FLIP heat maps against the reference with a colour bar, and a row showing where each
// method's silhouette differs from the reference's, drawn over the reference render.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "image/image.h"

namespace relief {

struct StillColumn {
  std::string title;                               // "bump"
  std::vector<std::string> caption;                // lines under the title: time, errors
  const Image* image = nullptr;                    // linear render with an "A" channel
  const std::vector<float>* flipMap = nullptr;     // null for the reference column
  const std::vector<uint8_t>* mismatch = nullptr;  // mismatchClasses(reference, *image)
};

// Writes a PNG (atomically). `reference` is the render the maps compare against.
void writeComparisonStill(const std::vector<StillColumn>& columns, const Image& reference,
                          const std::string& heading, const std::string& path);

}  // namespace relief

// compare.html: the interactive side of `relief compare`. One self-contained page (it opens
// from file://, where browsers refuse fetch() of local files, so everything is inside it):
// share/report/page.html filled in with report.css and the viewer (compare-viewer.html,
// compare.js). The renders travel as linear half-float RGB, base64, in the page's JSON block
// and are tone-mapped in the browser (2^exposure × value, then the sRGB curve, as relief's PNGs
// are at exposure 0); each method's FLIP map (one byte per pixel) and geometric-mismatch mask
// (one byte: 0 none, 1 reference only, 2 method only, 3 another surface) ride along as
// overlays. About 8 bytes per pixel for the reference and 10.7 per other method.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "image/image.h"

namespace relief {

struct PageRun {
  std::string name;
  const Image* image = nullptr;              // linear, with R, G, B
  const std::vector<float>* flip = nullptr;  // width·height in [0,1]; null for the reference
  const std::vector<uint8_t>* mismatch =
      nullptr;  // mismatchClasses (compare/metrics.h); null for the reference
};

// The page. `figures` is compare.json; runs[0] is the reference. `figuresKey` names the
// object of per-run figures in it ("methods" or "variants").
std::string comparePage(const std::string& heading, const nlohmann::json& figures,
                        const std::string& figuresKey, const std::vector<PageRun>& runs);

// About how many bytes the page holds for `runs` renders of width × height (the reference's
// 8 per pixel and every other run's 10.7: base64 half-float RGB, FLIP map and mismatch mask).
size_t comparePageBytes(int width, int height, size_t runs);

// Helpers of the page, public for tests.
std::string base64(std::string_view bytes);
// Little-endian IEEE half floats of R, G, B per pixel (row-major).
std::string halfRgb(const Image& image);

}  // namespace relief

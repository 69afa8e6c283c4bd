#include "compare/still.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <filesystem>

#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "image/image_io.h"

namespace relief {

namespace {

constexpr const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
constexpr const char* kFontBold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";

// Linear RGB (+A) → display sRGB, 3 channels.
OIIO::ImageBuf toDisplay(const Image& img, float dim = 1.0f) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(img.width, img.height, 3, OIIO::TypeDesc::FLOAT));
  const int r = img.channelIndex("R"), g = img.channelIndex("G"), b = img.channelIndex("B");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float px[3] = {linearToSrgb(img.at(x, y, r)) * dim, linearToSrgb(img.at(x, y, g)) * dim,
                           linearToSrgb(img.at(x, y, b)) * dim};
      buf.setpixel(x, y, px, 3);
    }
  return buf;
}

OIIO::ImageBuf fromImage(const Image& rgb) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(rgb.width, rgb.height, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x) {
      const float px[3] = {rgb.at(x, y, 0), rgb.at(x, y, 1), rgb.at(x, y, 2)};
      buf.setpixel(x, y, px, 3);
    }
  return buf;
}

// Pixel-exact enlargement (nearest neighbour) by an integer factor: small renders are shown
// bigger so their captions fit above them, and every pixel stays visible as a block.
OIIO::ImageBuf enlarged(const OIIO::ImageBuf& src, int factor) {
  if (factor == 1) return src;
  const OIIO::ROI roi(0, src.spec().width * factor, 0, src.spec().height * factor, 0, 1, 0,
                      src.nchannels());
  return OIIO::ImageBufAlgo::resample(src, /*interpolate=*/false, roi);
}

}  // namespace

void writeComparisonStill(const std::vector<StillColumn>& columns, const Image& reference,
                          const std::string& heading, const std::string& path) {
  // Columns at least kMinColumn wide, so the widest caption ("0.09 s render (0.12 s total)",
  // "displacement (reference)") fits: renders narrower than that are enlarged by an integer factor.
  constexpr int kMinColumn = 260;
  const int zoom = std::max(1, (kMinColumn + reference.width - 1) / reference.width);
  const int w = reference.width * zoom, h = reference.height * zoom, n = int(columns.size());
  const int pad = 12, titleH = 30, captionLine = 18;
  size_t maxLines = 0;
  for (const auto& c : columns) maxLines = std::max(maxLines, c.caption.size());
  const int labelH = titleH + int(maxLines) * captionLine + 6;
  const int headH = 44, rowLabelW = 28, barW = 70;
  const int rowGap = 30;
  const int width = rowLabelW + n * (w + pad) + pad + barW;
  const int height = headH + labelH + 3 * h + 2 * rowGap + pad + 28;
  const bool haveFont = std::filesystem::exists(kFont);
  if (!haveFont)
    warnOnce(std::string("no font at ") + kFont + ": the comparison still has no labels");

  OIIO::ImageBuf canvas(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT));
  const float bg[3] = {1, 1, 1};
  OIIO::ImageBufAlgo::fill(canvas, bg);
  const float ink[3] = {0.08f, 0.08f, 0.1f}, grey[3] = {0.35f, 0.35f, 0.38f};
  auto text = [&](int x, int y, const std::string& s, int size, const float* colour,
                  bool bold = false,
                  OIIO::ImageBufAlgo::TextAlignX ax = OIIO::ImageBufAlgo::TextAlignX::Left) {
    if (!haveFont) return;
    OIIO::ImageBufAlgo::render_text(canvas, x, y, s, size,
                                    bold && std::filesystem::exists(kFontBold) ? kFontBold : kFont,
                                    OIIO::cspan<float>(colour, 3), ax);
  };
  text(pad, 30, heading, 22, ink, true);

  const int row0 = headH + labelH, row1 = row0 + h + rowGap, row2 = row1 + h + rowGap;
  // Row labels, written sideways would need rotation: short words above each row instead.
  text(rowLabelW, row1 - 8, "FLIP error against the reference (0 = identical)", 15, grey);
  text(rowLabelW, row2 - 8,
       "geometric mismatches over the reference: magenta = reference only, cyan = method only, "
       "yellow = another surface",
       15, grey);

  for (int i = 0; i < n; ++i) {
    const StillColumn& c = columns[i];
    const int x0 = rowLabelW + i * (w + pad) + pad;
    text(x0, headH + 22, c.title, 20, ink, true);
    for (size_t l = 0; l < c.caption.size(); ++l)
      text(x0, headH + titleH + 12 + int(l) * captionLine, c.caption[l], 14, grey);
    OIIO::ImageBufAlgo::paste(canvas, x0, row0, 0, 0, enlarged(toDisplay(*c.image), zoom));
    if (c.flipMap) {
      OIIO::ImageBufAlgo::paste(
          canvas, x0, row1, 0, 0,
          enlarged(fromImage(errorHeatmap(*c.flipMap, reference.width, reference.height, 1.0f)),
                   zoom));
    } else {
      const float panel[3] = {0.93f, 0.93f, 0.94f};
      OIIO::ImageBufAlgo::fill(canvas, panel, OIIO::ROI(x0, x0 + w, row1, row1 + h));
      text(x0 + w / 2, row1 + h / 2, "reference", 18, grey, false,
           OIIO::ImageBufAlgo::TextAlignX::Center);
    }
    // Silhouette overlay: the reference, dimmed, with this method's geometric mismatches.
    OIIO::ImageBuf overlay = toDisplay(reference, 0.55f);
    const std::vector<uint8_t>& mismatch = *c.mismatch;
    const float colours[4][3] = {{0, 0, 0}, {1, 0, 0.85f}, {0, 0.9f, 1}, {1, 0.85f, 0}};
    int64_t differing = 0;
    for (int y = 0; y < reference.height; ++y)
      for (int x = 0; x < reference.width; ++x) {
        const uint8_t m = mismatch[size_t(y) * reference.width + x];
        if (!m) continue;
        ++differing;
        overlay.setpixel(x, y, colours[m], 3);  // magenta, cyan, yellow
      }
    OIIO::ImageBufAlgo::paste(canvas, x0, row2, 0, 0, enlarged(overlay, zoom));
    text(x0 + 6, row2 + h + 18, std::to_string(differing) + " pixels differ", 15, grey);
  }
  // Colour bar for the heat maps.
  const int bx = rowLabelW + n * (w + pad) + pad + 8, barInner = 18;
  OIIO::ImageBufAlgo::paste(canvas, bx, row1, 0, 0, fromImage(colorBar(barInner, h, 1.0f)));
  text(bx + barInner + 4, row1 + 12, "1.0", 14, grey);
  text(bx + barInner + 4, row1 + h / 2 + 5, "0.5", 14, grey);
  text(bx + barInner + 4, row1 + h, "0", 14, grey);

  OIIO::ImageBuf clamped;
  OIIO::ImageBufAlgo::clamp(clamped, canvas, 0.0f, 1.0f);
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
    OIIO::ImageSpec spec = clamped.spec();
    spec.set_format(OIIO::TypeDesc::UINT8);
    return out.open(name, spec) && clamped.write(&out) && out.close();
  });
}

}  // namespace relief

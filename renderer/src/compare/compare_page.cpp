#include "compare/compare_page.h"

#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <sstream>
#include <stdexcept>

#include "compare/metrics.h"
#include "compare_page_files.h"
#include "core/format.h"
#include "core/html.h"

namespace relief {

namespace {

using nlohmann::json;

std::string pageFile(std::string_view name) {
  const std::string_view contents = embedded::compare_page_files(name);
  if (contents.empty()) throw std::logic_error("page file " + std::string(name) + " not embedded");
  return std::string(contents);
}

std::string displayNumber(const json& v) {
  if (v.is_number_float()) return formatString("%.4g", v.get<double>());
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// Keys down the side, runs across; every cell carries its exact compare.json value in
// data-value (what the tests compare), the text shows four significant digits.
std::string figuresTable(const json& perRun, const std::vector<PageRun>& runs) {
  std::vector<std::string> keys;
  for (const PageRun& run : runs)
    for (const auto& [key, value] : perRun.at(run.name).items())
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  std::ostringstream h;
  h << "<table class=\"figures\" id=\"figures\">\n<tr><th></th>";
  for (size_t i = 0; i < runs.size(); ++i)
    h << "<th>" << escapeHtml(runs[i].name) << (i == 0 ? " (reference)" : "") << "</th>";
  h << "</tr>\n";
  for (const std::string& key : keys) {
    h << "<tr><th><code>" << escapeHtml(key) << "</code></th>";
    for (const PageRun& run : runs) {
      const json& entry = perRun.at(run.name);
      if (!entry.contains(key)) {
        h << "<td>&mdash;</td>";
        continue;
      }
      h << "<td data-run=\"" << escapeHtml(run.name) << "\" data-key=\"" << escapeHtml(key)
        << "\" data-value=\"" << escapeHtml(entry[key].dump()) << "\">"
        << escapeHtml(displayNumber(entry[key])) << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
  return h.str();
}

std::string bytesOf(const std::vector<uint8_t>& v) {
  return std::string(v.begin(), v.end());
}

std::string flipBytes(const std::vector<float>& map) {
  std::string out(map.size(), '\0');
  for (size_t i = 0; i < map.size(); ++i) {
    const float v = map[i] >= 0 ? (map[i] <= 1 ? map[i] : 1.0f) : 0.0f;  // NaN → 0
    out[i] = char(uint8_t(v * 255.0f + 0.5f));
  }
  return out;
}

// What the script needs: the size, the runs' pixels, magma as 256 display colours, and
// compare.json itself.
json pageData(const json& figures, const std::string& figuresKey,
              const std::vector<PageRun>& runs) {
  const Image& reference = *runs.front().image;
  json layers = json::array();
  for (const PageRun& run : runs) {
    if (run.image->width != reference.width || run.image->height != reference.height)
      throw std::invalid_argument("compare page: " + run.name + " differs in size");
    layers.push_back({{"name", run.name},
                      {"rgb", base64(halfRgb(*run.image))},
                      {"flip", run.flip ? json(base64(flipBytes(*run.flip))) : json()},
                      {"mismatch", run.mismatch ? json(base64(bytesOf(*run.mismatch))) : json()}});
  }
  json palette = json::array();
  for (int i = 0; i < 256; ++i) {
    const std::array<float, 3> c = magma(float(i) / 255.0f);
    palette.push_back({int(c[0] * 255 + 0.5f), int(c[1] * 255 + 0.5f), int(c[2] * 255 + 0.5f)});
  }
  return {{"width", reference.width}, {"height", reference.height}, {"figures_key", figuresKey},
          {"figures", figures},       {"layers", layers},           {"magma", palette}};
}

}  // namespace

size_t comparePageBytes(int width, int height, size_t runs) {
  const double pixels = double(std::max(0, width)) * double(std::max(0, height));
  const double others = runs > 0 ? double(runs - 1) : 0.0;
  return size_t(pixels * (8.0 + 10.7 * others)) + (size_t(64) << 10);  // and the page itself
}

std::string base64(std::string_view bytes) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = 0;
    for (size_t k = 0; k < 3; ++k) v = v << 8 | (k < n ? uint8_t(bytes[i + k]) : 0u);
    for (size_t k = 0; k < 4; ++k) out += k <= n ? kDigits[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

std::string halfRgb(const Image& image) {
  const int ch[3] = {image.channelIndex("R"), image.channelIndex("G"), image.channelIndex("B")};
  if (ch[0] < 0 || ch[1] < 0 || ch[2] < 0)
    throw std::invalid_argument("compare page: an image without R, G and B");
  const size_t pixels = size_t(image.width) * image.height, nc = image.channels.size();
  std::string out(pixels * 6, '\0');
  for (size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < 3; ++c) {
      const uint16_t bits = Imath::half(image.pixels[p * nc + size_t(ch[c])]).bits();
      out[p * 6 + size_t(c) * 2] = char(bits & 0xff);
      out[p * 6 + size_t(c) * 2 + 1] = char(bits >> 8);
    }
  return out;
}

std::string comparePage(const std::string& heading, const json& figures,
                        const std::string& figuresKey, const std::vector<PageRun>& runs) {
  if (runs.empty()) throw std::invalid_argument("compare page: no run");
  const std::string content = fillTemplate(
      pageFile("compare-viewer.html"),
      {{"heading", escapeHtml(heading)}, {"table", figuresTable(figures.at(figuresKey), runs)}});
  return fillTemplate(pageFile("page.html"),
                      {{"title", escapeHtml(heading)},
                       {"page", "compare"},
                       {"style", pageFile("report.css")},
                       {"content", content},
                       {"data", scriptSafeJson(pageData(figures, figuresKey, runs))},
                       {"script", pageFile("report.js") + "\n" + pageFile("compare.js")}});
}

}  // namespace relief

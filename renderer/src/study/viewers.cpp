#include "study/viewers.h"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "compare/compare_page.h"
#include "compare/flip.h"
#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/format.h"
#include "image/image_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

namespace {

// The run's layer as the page holds it: RGB only (the surface channels have served the
// mismatch classes), with its FLIP map and mismatch classes against the reference.
struct ViewerLayer {
  std::string name;
  Image rgb;
  std::vector<float> flip;
  std::vector<uint8_t> mismatch;
};

Image rgbOnly(const Image& image) {
  Image out;
  out.width = image.width;
  out.height = image.height;
  out.channels = {"R", "G", "B"};
  const int ch[3] = {image.channelIndex("R"), image.channelIndex("G"), image.channelIndex("B")};
  const size_t pixels = size_t(image.width) * image.height, nc = image.channels.size();
  out.pixels.resize(pixels * 3);
  for (size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < 3; ++c)
      out.pixels[p * 3 + size_t(c)] = image.pixels[p * nc + size_t(ch[c])];
  return out;
}

json rowFigures(const StudyRow& row) {
  return {{"method", row.method},
          {"spp", row.spp},
          {"total_s", row.totalSeconds},
          {"rmse", row.rmse},
          {"flip", row.flip},
          {"silhouette_iou", row.silhouetteIou},
          {"interior_rmse", row.interiorRmse}};
}

struct Variant {
  std::vector<const StudyRow*> rows;  // in plan order
};

// One variant's page; false when it would pass the budget or its reference is missing.
bool writeVariantPage(const StudyPlan& plan, const fs::path& dir, const std::string& sceneKey,
                      const Variant& variant, bool quiet, size_t budgetBytes) {
  const fs::path referencePath = dir / "references" / (sceneKey + ".exr");
  std::error_code ec;
  if (!fs::exists(referencePath, ec)) return false;
  const Image reference = readImage(referencePath.string());
  const size_t bytes = comparePageBytes(reference.width, reference.height, variant.rows.size() + 1);
  const fs::path page = dir / "viewers" / (sceneKey + ".html");
  if (bytes > budgetBytes) {
    fs::remove(page, ec);
    if (!quiet)
      std::fprintf(stderr,
                   "relief: note: no viewer for %s: it would be about %zu MB for %zu renders of "
                   "%dx%d, over the %zu MB a browser opens\n",
                   sceneKey.c_str(), bytes >> 20, variant.rows.size() + 1, reference.width,
                   reference.height, budgetBytes >> 20);
    return false;
  }
  std::vector<ViewerLayer> layers;
  json perRun = {{"reference", {{"method", plan.reference.method}, {"spp", plan.reference.spp}}}};
  for (const StudyRow* row : variant.rows) {
    const Image image = readImage((dir / "renders" / (row->key + ".exr")).string());
    layers.push_back(
        {row->key, rgbOnly(image), flip(reference, image).map, mismatchClasses(reference, image)});
    perRun[row->key] = rowFigures(*row);
  }
  const Image referenceRgb = rgbOnly(reference);
  std::vector<PageRun> runs = {{"reference", &referenceRgb, nullptr, nullptr}};
  for (const ViewerLayer& l : layers) runs.push_back({l.name, &l.rgb, &l.flip, &l.mismatch});
  const std::string heading =
      "relief study " + plan.name + ": " + sceneKey + ", " + std::to_string(reference.width) + "x" +
      std::to_string(reference.height) + " (reference " + plan.reference.method + ", " +
      std::to_string(plan.reference.spp) + " spp)";
  writeFileAtomically(page.string(), comparePage(heading, {{"runs", perRun}}, "runs", runs));
  return true;
}

}  // namespace

std::string studyViewerLink(const std::string& sceneKey, const std::string& runKey) {
  const auto encode = [](const std::string& s) {
    std::string out;
    for (unsigned char c : s)
      out += std::isalnum(c) || c == '-' || c == '_' || c == '.' ? std::string(1, char(c))
                                                                 : formatString("%%%02X", c);
    return out;
  };
  return "viewers/" + encode(sceneKey) + ".html#a=" + encode(runKey) + "&b=reference";
}

size_t writeStudyViewers(const StudyPlan& plan, const std::vector<StudyRow>& rows,
                         const std::string& folder, bool quiet, size_t budgetBytes) {
  const fs::path dir = folder;
  std::map<std::string, const StudyRow*> rowOf;
  for (const StudyRow& row : rows) rowOf[row.key] = &row;
  std::vector<std::string> order;  // scene keys, first seen first
  std::map<std::string, Variant> variants;
  std::error_code ec;
  for (const StudyRun& run : plan.runs) {
    const auto row = rowOf.find(run.key(plan));
    if (row == rowOf.end() || !fs::exists(dir / "renders" / (row->first + ".exr"), ec)) continue;
    const std::string sceneKey = run.sceneKey(plan);
    if (!variants.count(sceneKey)) order.push_back(sceneKey);
    variants[sceneKey].rows.push_back(row->second);
  }
  fs::create_directories(dir / "viewers", ec);
  json links = json::object();
  size_t pages = 0;
  for (const std::string& sceneKey : order) {
    const Variant& variant = variants[sceneKey];
    if (!writeVariantPage(plan, dir, sceneKey, variant, quiet, budgetBytes)) continue;
    ++pages;
    for (const StudyRow* row : variant.rows) links[row->key] = studyViewerLink(sceneKey, row->key);
  }
  writeFileAtomically((dir / "viewers" / "viewers.json").string(), links.dump(2) + "\n");
  return pages;
}

}  // namespace relief

#include "render/render_stats.h"

namespace relief {

nlohmann::json memoryAndDicingKeys(const MemoryAccount& memory, const DicingStats& dicing,
                                   bool dices) {
  nlohmann::json j = {
      {"geometry_bytes", memory.geometry},      {"embree_bytes", memory.embree},
      {"embree_peak_bytes", memory.embreePeak}, {"dicing_peak_bytes", memory.dicingPeak},
      {"texture_bytes", memory.textures},       {"peak_memory_bytes", memory.peak()}};
  if (dices) {
    j["dicing_rate_requested"] = dicing.rateRequested;
    j["dicing_edges_on_screen"] = dicing.edgesOnScreen;
    j["dicing_edge_px_median"] = dicing.edgePxMedian;
    j["dicing_edge_px_p99"] = dicing.edgePxP99;
    j["dicing_edge_px_max"] = dicing.edgePxMax;
    j["dicing_edges_over_rate"] = dicing.edgesOverRate;
    // The share of the relief's surface diced at the dicing rate (auto; 1 for the others).
    j["dicing_fine_area_fraction"] = dicing.fineAreaFraction;
    // Memory per displaced triangle at peak: the meshes with the larger of dicing's tables
    // and Embree's build (textures apart), over the triangles dicing made.
    if (dicing.trianglesAfter > 0)
      j["bytes_per_triangle"] = double(memory.geometryPeak()) / double(dicing.trianglesAfter);
  }
  return j;
}

}  // namespace relief

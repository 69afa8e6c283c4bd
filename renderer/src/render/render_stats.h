// Memory figures that --stats, compare.json, bench and study report alike.
#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>

#include "core/process_memory.h"  // peakMemoryBytes, which they report too
#include "render/renderer.h"

namespace relief {

// The keys --stats, compare.json, bench and study share for one render's memory:
// geometry_bytes, embree_bytes, embree_peak_bytes, dicing_peak_bytes, texture_bytes and
// peak_memory_bytes (MemoryAccount::peak); with `dices` (displacement, hybrid) also
// dicing_rate_requested, dicing_edges_on_screen, dicing_edge_px_median, dicing_edge_px_p99,
// dicing_edge_px_max and dicing_edges_over_rate (the achieved edge lengths, DicingStats).
nlohmann::json memoryAndDicingKeys(const MemoryAccount& memory, const DicingStats& dicing,
                                   bool dices);

}  // namespace relief

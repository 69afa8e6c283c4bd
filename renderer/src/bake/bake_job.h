// `relief bake`: LOW and HIGH loaded, HIGH's normals baked over LOW's UVs (bake/baker.h) and
// written as a normal map; optionally height, ambient-occlusion and miss-mask maps from the
// same rays, and --stats JSON.
#pragma once
#include <string>

#include "bake/baker.h"

namespace relief {

struct BakeJobOptions {
  std::string low, high;  // HIGH empty with highDisplaced: LOW's own relief, diced
  bool highDisplaced = false;
  float dicingRate = 1.0f;  // highDisplaced: max edge length in pixels of LOW's camera
  std::string output;       // the normal map: .png, .exr, .tif
  std::string heightMap, aoMap, missMask, statsPath;  // "" = not written
  int size = 1024, bits = 8;
  std::string space = "tangent", cageHit = "nearest";
  long long seed = 0;  // checked: 0..4294967295
  // Cage distance, samples, padding, AO samples and distance, threads, quiet; size, space,
  // cage hit and seed come from the fields above.
  BakeOptions bake;
};

// Checks every option and output before loading, refuses an output over an input or over
// another output, bakes, writes the maps (and the stats) and warns about skipped triangles
// and missed texels. Returns the bake's result (for the summary). Throws InputError for bad
// input, WriteError when a file cannot be written.
BakeResult bakeToFiles(const BakeJobOptions& options);

// The BakeOptions `options` asks for (size, space, cage hit, seed; AO samples 32 by default
// with an AO map, 0 without one).
BakeOptions resolvedBakeOptions(const BakeJobOptions& options);

}  // namespace relief

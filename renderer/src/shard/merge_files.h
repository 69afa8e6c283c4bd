// `relief merge`: part files of one render (relief render --crop/--samples/--tile) read,
// checked and merged (shard/partial_image.h) into one EXR.
#pragma once
#include <string>
#include <vector>

namespace relief {

struct MergeFilesOptions {
  std::vector<std::string> parts;  // part EXRs, any order
  std::string output;              // .exr
  bool allowIncomplete = false;    // write what the parts cover, marked relief:partial
};

struct MergeFilesResult {
  int width = 0, height = 0;
  std::string missing;  // what the merged image lacks (relief:missing); "" when complete
};

// Every part's header is read and checked before any pixels; then the parts are merged one at
// a time and the result written under a lock. Throws InputError for a missing file, a file
// that is no part, incompatible or overlapping parts, an incomplete set (unless
// allowIncomplete) or an output over a part.
MergeFilesResult mergePartFiles(const MergeFilesOptions& options);

}  // namespace relief

#include "shard/merge_files.h"

#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "image/image_io.h"
#include "shard/partial_image.h"

namespace relief {

MergeFilesResult mergePartFiles(const MergeFilesOptions& options) {
  if (lowerExtension(options.output) != ".exr")
    throw InputError(options.output + ": relief merge writes .exr (all channels and the metadata)");
  refuseOutputOverInput(options.output, options.parts, "-o");
  const OutputLock lock(lockFileBeside(options.output), options.output,
                        OutputLock::IfUncreatable::Proceed);
  // Headers first: every check is made before any pixels are read.
  std::vector<PartInfo> parts;
  for (const auto& file : options.parts) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw InputError(file +
                       (std::filesystem::exists(file, ec) ? ": not a file" : ": no such file"));
    parts.push_back(describePart(file, readImageHeader(file)));
  }
  const Image merged = mergeParts(
      parts, [&](size_t i) { return readImage(parts[i].file); }, options.allowIncomplete);
  writeImage(merged, options.output);
  MergeFilesResult result;
  result.width = merged.width;
  result.height = merged.height;
  if (const std::string* missing = findMetadata(merged, kMetaMissing)) result.missing = *missing;
  return result;
}

}  // namespace relief

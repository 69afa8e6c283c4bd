// relief merge's library call (shard/merge_files.h) on parts the render job itself wrote:
// bands merge into exactly the pixels of a whole render, an incomplete set needs
// allowIncomplete, and bad requests are refused before anything is written.
#include "shard/merge_files.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "image/image_io.h"
#include "render/render_job.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

std::string renderBand(const TempDir& dir, const std::string& name, int index, int count) {
  RenderJobOptions job;
  job.scene.scene = sourcePath("scenes/default.json");
  job.scene.res = "20x12";
  job.scene.spp = 2;
  job.scene.quiet = true;
  job.output = (dir / name).string();
  if (count > 0) {
    job.tile = std::to_string(index) + "/" + std::to_string(count);
    job.bandIndex = index;
    job.bandCount = count;
  }
  renderToFile(job);
  return job.output;
}

TEST(MergeFiles, BandsMergeIntoThePixelsOfTheWholeRender) {
  TempDir dir("relief-merge-files");
  const std::string whole = renderBand(dir, "whole.exr", 0, 0);
  MergeFilesOptions options;
  options.parts = {renderBand(dir, "b1.exr", 1, 2), renderBand(dir, "b0.exr", 0, 2)};
  options.output = (dir / "merged.exr").string();
  const MergeFilesResult r = mergePartFiles(options);
  EXPECT_EQ(r.width, 20);
  EXPECT_EQ(r.height, 12);
  EXPECT_EQ(r.missing, "");
  EXPECT_TRUE(bitIdentical(readImage(options.output), readImage(whole)));
}

TEST(MergeFiles, AnIncompleteSetMergesOnlyWhenAllowed) {
  TempDir dir("relief-merge-files");
  MergeFilesOptions options;
  options.parts = {renderBand(dir, "b0.exr", 0, 3)};
  options.output = (dir / "merged.exr").string();
  EXPECT_THROW(mergePartFiles(options), InputError);
  EXPECT_FALSE(std::filesystem::exists(options.output));
  options.allowIncomplete = true;
  const MergeFilesResult r = mergePartFiles(options);
  EXPECT_EQ(r.missing, "crop 0,4,20,12 samples 0:2");
  const Image merged = readImageHeader(options.output);
  EXPECT_EQ(merged.metadata.at(kMetaPartial), "1");
}

TEST(MergeFiles, BadRequestsAreRefusedNamingTheFile) {
  TempDir dir("relief-merge-files");
  MergeFilesOptions options;
  options.parts = {renderBand(dir, "b0.exr", 0, 2)};
  options.output = (dir / "merged.png").string();
  EXPECT_THROW(mergePartFiles(options), InputError);
  options.output = options.parts[0];  // over its own input
  EXPECT_THROW(mergePartFiles(options), InputError);
  options.output = (dir / "merged.exr").string();
  options.parts.push_back((dir / "missing.exr").string());
  try {
    mergePartFiles(options);
    ADD_FAILURE() << "a missing part was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.exr: no such file"), std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(options.output));
}

}  // namespace
}  // namespace relief::test

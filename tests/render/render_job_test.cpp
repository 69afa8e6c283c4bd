// The render job (render/render_job.h) called directly: a whole render with its stats, a band
// resolved to rows of the frame, checks made before the scene is loaded, and where an
// interrupted render may go.
#include "render/render_job.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

RenderJobOptions smallJob(const std::string& output) {
  RenderJobOptions job;
  job.scene.scene = sourcePath("scenes/default.json");
  job.scene.res = "24x16";
  job.scene.spp = 2;
  job.scene.quiet = true;
  job.output = output;
  return job;
}

std::string metadata(const Image& image, const char* key) {
  const std::string* v = findMetadata(image, key);
  return v ? *v : "(none)";
}

TEST(RenderJob, AWholeRenderWritesTheImageAndItsStats) {
  TempDir dir("relief-render-job");
  RenderJobOptions job = smallJob((dir / "out.exr").string());
  job.statsPath = (dir / "stats.json").string();
  job.scene.threads = 2;
  const RenderJobResult r = renderToFile(job);
  EXPECT_EQ(r.outcome, RenderJobResult::Outcome::Complete);
  EXPECT_EQ(r.written, job.output);
  EXPECT_EQ(r.width, 24);
  EXPECT_EQ(r.height, 16);
  EXPECT_EQ(r.spp, 2);
  EXPECT_EQ(formatCrop(r.crop), "0,0,24,16");
  EXPECT_EQ(formatSampleRange(r.samples), "0:2");
  const Image image = readImage(job.output);
  EXPECT_EQ(image.width, 24);
  EXPECT_EQ(metadata(image, kMetaSpp), "2");
  EXPECT_NE(metadata(image, kMetaFingerprint), "(none)");
  EXPECT_EQ(metadata(image, kMetaCrop), "(none)");  // a whole render is no part
  std::ifstream in(job.statsPath);
  const nlohmann::json stats = nlohmann::json::parse(in);
  EXPECT_EQ(stats["width"], 24);
  EXPECT_EQ(stats["spp"], 2);
  EXPECT_EQ(stats["threads"], 2);
  EXPECT_EQ(stats["partial"], false);
  EXPECT_GT(stats["camera_rays"].get<double>(), 0);
}

TEST(RenderJob, ABandIsItsShareOfTheRowsAndMarkedAsAPart) {
  TempDir dir("relief-render-job");
  RenderJobOptions job = smallJob((dir / "band.exr").string());
  job.tile = "1/3";
  job.bandIndex = 1;
  job.bandCount = 3;
  const RenderJobResult r = renderToFile(job);
  EXPECT_EQ(formatCrop(r.crop), "0,5,24,10");  // rows [16·1/3, 16·2/3)
  const Image part = readImageHeader(job.output);
  EXPECT_EQ(metadata(part, kMetaCrop), "0,5,24,10");
  EXPECT_EQ(metadata(part, kMetaSamples), "0:2");
  EXPECT_EQ(formatCrop(part.window()), "0,5,24,10");
}

TEST(RenderJob, OutputsAndPartsAreCheckedBeforeTheSceneIsRead) {
  TempDir dir("relief-render-job");
  auto refusal = [&](RenderJobOptions job) {
    job.scene.scene = (dir / "no-such-scene.json").string();  // never reached
    try {
      renderToFile(job);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  RenderJobOptions job = smallJob((dir / "out.bmp").string());
  EXPECT_NE(refusal(job).find("unknown output format '.bmp'"), std::string::npos);
  job.output = (dir / "part.png").string();
  job.crop = "0,0,8,8";
  EXPECT_NE(refusal(job).find("must be .exr"), std::string::npos);
  job.output = (dir / "part.exr").string();
  job.half = true;
  EXPECT_NE(refusal(job).find("--half"), std::string::npos);
  job.half = false;
  job.crop = "0,0,8";
  EXPECT_NE(refusal(job).find("--crop: expected X0,Y0,X1,Y1"), std::string::npos);
  job.crop.clear();
  job.samples = "3";
  EXPECT_NE(refusal(job).find("--samples: expected A:B"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "part.exr"));
}

TEST(RenderJob, APartOutsideTheFrameOrItsSamplesIsRefused) {
  TempDir dir("relief-render-job");
  RenderJobOptions job = smallJob((dir / "part.exr").string());
  job.crop = "0,0,25,16";
  EXPECT_THROW(renderToFile(job), InputError);
  job.crop.clear();
  job.samples = "1:3";  // spp is 2
  EXPECT_THROW(renderToFile(job), InputError);
  job.samples.clear();
  job.tile = "0/17";
  job.bandCount = 17;  // more bands than 16 rows
  EXPECT_THROW(renderToFile(job), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "part.exr"));
}

TEST(PartialOutput, GoesBesideTheOutputUnlessItIsAPartialOfTheSameRender) {
  EXPECT_EQ(partialPathFor("dir/out.exr"), "dir/out.partial.exr");
  EXPECT_EQ(partialPathFor("out.png"), "out.partial.png");
  TempDir dir("relief-render-job");
  Image partial;
  partial.width = partial.height = 2;
  partial.channels = {"R", "G", "B"};
  partial.pixels.assign(12, 0.5f);
  partial.metadata[kMetaPartial] = "1";
  partial.metadata[kMetaFingerprint] = "abc";
  const std::string file = (dir / "out.exr").string();
  EXPECT_TRUE(partialMayReplace(file, partial));  // nothing there
  Image complete = partial;
  complete.metadata.erase(kMetaPartial);
  writeImage(complete, file);
  EXPECT_FALSE(partialMayReplace(file, partial));  // a complete image is kept
  writeImage(partial, file);
  EXPECT_TRUE(partialMayReplace(file, partial));  // an earlier partial of this render
  Image other = partial;
  other.metadata[kMetaFingerprint] = "def";
  EXPECT_FALSE(partialMayReplace(file, other));  // another render's partial is kept
  writeTextFile(file, "not an image");
  EXPECT_FALSE(partialMayReplace(file, partial));
}

}  // namespace
}  // namespace relief::test

// Splitting a render and merging it back (`relief render --crop/--samples`, `relief merge`):
// the default scene at 48×32, 4 spp, rendered whole and in parts. Crops with edges that are
// not on the 16-pixel tile grid merge into bit-identical pixels; sample ranges 0:1, 1:3, 3:4
// merge into the same image within float rounding (variance included); and crops × sample
// ranges together. An incomplete set merges only with --allow-incomplete, marked partial.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "image/image_io.h"
#include "shard/partial_image.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

std::string renderPart(const TempDir& dir, const std::string& name,
                       const std::vector<std::string>& extra) {
  const std::string out = (dir / name).string();
  renderSmallDefault(out, extra);
  return out;
}

Image merge(const TempDir& dir, const std::vector<std::string>& parts,
            const std::string& name = "merged.exr", const std::vector<std::string>& extra = {}) {
  const std::string out = (dir / name).string();
  std::vector<std::string> args = {"merge"};
  args.insert(args.end(), parts.begin(), parts.end());
  args.insert(args.end(), {"-o", out, "--quiet"});
  args.insert(args.end(), extra.begin(), extra.end());
  const ProcessResult r = runRelief(args);
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  if (!r.exited || r.exitCode != 0) return {};
  return readImage(out);
}

std::map<std::string, std::string> reliefMetadata(const Image& img) {
  std::map<std::string, std::string> m;
  for (const auto& [k, v] : img.metadata)
    if (k.rfind("relief:", 0) == 0) m[k] = v;
  return m;
}

// Float rounding. The parts store float means, each within 2^-24 relative of the double the
// film had, and the merge rounds once more: a few ulps, so 4·2^-24 relative for the means
// (R G B, A, Z, albedo) and 1e-6 for the unit normal's components. The variance of the mean
// also takes the difference δ of two float-rounded part means in its between-parts term
// δ²·na·nb/n, an error of ~2^-24·|mean|/|δ| relative that only grows where the variance is
// tiny next to the mean²: 1e-5 relative plus 1e-7·mean² absolute.
struct Difference {
  double maxRelativeMean = 0, maxRelativeVariance = 0, maxNormal = 0;
};

Difference expectMergedNear(const Image& got, const Image& want) {
  Difference d;
  EXPECT_EQ(got.channels, want.channels);
  EXPECT_EQ(got.pixels.size(), want.pixels.size());
  if (got.channels != want.channels || got.pixels.size() != want.pixels.size()) return d;
  const size_t nc = want.channels.size();
  size_t failures = 0;
  for (size_t i = 0; i < want.pixels.size(); ++i) {
    const std::string& name = want.channels[i % nc];
    const double a = got.pixels[i], b = want.pixels[i], diff = std::abs(a - b);
    const double scale = std::max(std::abs(a), std::abs(b));
    double tol = 4 * 0x1p-24 * scale;
    if (name.rfind("N.", 0) == 0) {
      tol = 1e-6;
      d.maxNormal = std::max(d.maxNormal, diff);
    } else if (name.rfind("variance.", 0) == 0) {
      const double mean = want.pixels[i - i % nc + want.channelIndex(name.substr(9))];
      tol = 1e-5 * std::abs(b) + 1e-7 * mean * mean;
      if (scale > 0) d.maxRelativeVariance = std::max(d.maxRelativeVariance, diff / scale);
    } else if (scale > 0) {
      d.maxRelativeMean = std::max(d.maxRelativeMean, diff / scale);
    }
    if (diff > tol && failures++ < 10)
      ADD_FAILURE() << name << " of pixel (" << (i / nc) % want.width << ", "
                    << (i / nc) / want.width << "): merged " << a << ", whole " << b;
  }
  EXPECT_EQ(failures, 0u);
  return d;
}

void report(const Difference& d) {
  std::printf("  max relative difference: means %.3g, variances %.3g; normals %.3g absolute\n",
              d.maxRelativeMean, d.maxRelativeVariance, d.maxNormal);
  ::testing::Test::RecordProperty("max_relative_mean", std::to_string(d.maxRelativeMean));
  ::testing::Test::RecordProperty("max_relative_variance", std::to_string(d.maxRelativeVariance));
}

TEST(CliMerge, CropsMergeIntoBitIdenticalPixels) {
  TempDir dir("relief-merge");
  const Image whole = readImage(renderPart(dir, "whole.exr", {}));
  ASSERT_EQ(whole.width, 48);
  // Four crops whose edges (x 21 and 37, y 13) are off the 16-pixel tile grid.
  const std::vector<std::pair<std::string, std::string>> crops = {{"a.exr", "0,0,21,13"},
                                                                  {"b.exr", "21,0,48,13"},
                                                                  {"c.exr", "0,13,37,32"},
                                                                  {"d.exr", "37,13,48,32"}};
  std::vector<std::string> parts;
  for (const auto& [name, crop] : crops) parts.push_back(renderPart(dir, name, {"--crop", crop}));

  // A crop is an EXR of the crop's size placed in the frame by its data window, and its
  // pixels are the whole render's there.
  const Image b = readImage(parts[1]);
  EXPECT_EQ(b.width, 27);
  EXPECT_EQ(b.height, 13);
  EXPECT_EQ(b.originX, 21);
  EXPECT_EQ(b.originY, 0);
  EXPECT_EQ(b.fullWidth, 48);
  EXPECT_EQ(b.fullHeight, 32);
  EXPECT_EQ(b.metadata.at("relief:crop"), "21,0,48,13");
  EXPECT_EQ(b.metadata.at("relief:samples"), "0:4");
  for (int y = 0; y < b.height; ++y)
    for (const std::string& ch : whole.channels)
      for (int x = 0; x < b.width; ++x) {
        const float got = b.at(x, y, b.channelIndex(ch)),
                    want = whole.at(21 + x, y, whole.channelIndex(ch));
        ASSERT_EQ(std::memcmp(&got, &want, sizeof(float)), 0) << ch << " at (" << x << ", " << y;
      }

  std::reverse(parts.begin(), parts.end());  // any order
  const Image merged = merge(dir, parts);
  EXPECT_EQ(merged.channels, whole.channels);
  EXPECT_TRUE(bitIdentical(merged, whole));
  // The metadata of a render in one go: the same relief: keys, no crop or sample range.
  EXPECT_EQ(reliefMetadata(merged), reliefMetadata(whole));
  EXPECT_EQ(merged.metadata.count("relief:crop"), 0u);
  EXPECT_EQ(merged.originX + merged.originY + merged.fullWidth + merged.fullHeight, 0);
  for (const auto& name : dir.fileNames()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;

  // A render in one go is a part too: crop = the frame, samples = 0:spp.
  EXPECT_TRUE(bitIdentical(merge(dir, {(dir / "whole.exr").string()}, "alone.exr"), whole));
}

TEST(CliMerge, SampleRangesMergeWithinFloatRounding) {
  TempDir dir("relief-merge");
  const Image whole = readImage(renderPart(dir, "whole.exr", {}));
  const std::vector<std::string> parts = {renderPart(dir, "s13.exr", {"--samples", "1:3"}),
                                          renderPart(dir, "s01.exr", {"--samples", "0:1"}),
                                          renderPart(dir, "s34.exr", {"--samples", "3:4"})};
  const Image s01 = readImage(parts[1]);
  EXPECT_EQ(s01.width, 48);
  EXPECT_EQ(s01.metadata.at("relief:samples"), "0:1");
  EXPECT_EQ(s01.metadata.at("relief:crop"), "0,0,48,32");

  const Image merged = merge(dir, parts);
  ASSERT_FALSE(merged.pixels.empty());
  EXPECT_EQ(reliefMetadata(merged), reliefMetadata(whole));
  // Not vacuous: a part's floor pixel is not the whole render's...
  const Image s13 = readImage(parts[0]);
  EXPECT_GT(
      std::abs(s13.at(24, 28, s13.channelIndex("R")) - whole.at(24, 28, whole.channelIndex("R"))),
      1e-4f);
  // ...and the merge matches the whole within float rounding.
  report(expectMergedNear(merged, whole));

  // Given in another order, the very same bits.
  const Image again = merge(dir, {parts[2], parts[0], parts[1]}, "again.exr");
  EXPECT_TRUE(bitIdentical(again, merged));
}

TEST(CliMerge, CropsTimesSampleRanges) {
  TempDir dir("relief-merge");
  const Image whole = readImage(renderPart(dir, "whole.exr", {}));
  const std::vector<std::string> parts = {
      renderPart(dir, "top01.exr", {"--crop", "0,0,48,19", "--samples", "0:1"}),
      renderPart(dir, "top14.exr", {"--crop", "0,0,48,19", "--samples", "1:4"}),
      renderPart(dir, "bl02.exr", {"--crop", "0,19,29,32", "--samples", "0:2"}),
      renderPart(dir, "bl24.exr", {"--crop", "0,19,29,32", "--samples", "2:4"}),
      renderPart(dir, "br.exr", {"--crop", "29,19,48,32"})};
  const Image merged = merge(dir, parts);
  ASSERT_FALSE(merged.pixels.empty());
  report(expectMergedNear(merged, whole));
  // The crop with all its samples is copied bit for bit.
  const size_t nc = whole.channels.size();
  for (int y = 19; y < 32; ++y)
    EXPECT_EQ(std::memcmp(&merged.pixels[(size_t(y) * 48 + 29) * nc],
                          &whole.pixels[(size_t(y) * 48 + 29) * nc], 19 * nc * sizeof(float)),
              0)
        << "row " << y;
}

TEST(CliMerge, AllowIncompleteWritesWhatThereIsMarkedPartial) {
  TempDir dir("relief-merge");
  const std::string top = renderPart(dir, "top.exr", {"--crop", "0,0,48,16"});
  const std::string out = (dir / "merged.exr").string();
  const ProcessResult refused = runRelief({"merge", top, "-o", out, "--quiet"});
  EXPECT_TRUE(refused.exited && refused.exitCode == 2) << refused.describe();
  EXPECT_NE(refused.err.find("missing: crop 0,16,48,32 samples 0:4"), std::string::npos)
      << refused.describe();
  EXPECT_FALSE(fs::exists(out));

  const ProcessResult r = runRelief({"merge", top, "-o", out, "--quiet", "--allow-incomplete"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("incomplete"), std::string::npos) << r.describe();
  const Image merged = readImage(out);
  EXPECT_EQ(merged.width, 48);
  EXPECT_EQ(merged.height, 32);
  EXPECT_EQ(merged.metadata.at("relief:partial"), "1");
  EXPECT_EQ(merged.metadata.at("relief:missing"), "crop 0,16,48,32 samples 0:4");
  EXPECT_EQ(merged.at(5, 20, merged.channelIndex("G")), 0.0f);  // nobody rendered it
  EXPECT_GT(merged.at(5, 5, merged.channelIndex("G")), 0.0f);
  // An incomplete merge is not a part of anything.
  const ProcessResult again = runRelief({"merge", out, "-o", (dir / "x.exr").string()});
  EXPECT_TRUE(again.exited && again.exitCode == 2) << again.describe();
  EXPECT_NE(again.err.find("relief:partial"), std::string::npos) << again.describe();
}

}  // namespace
}  // namespace relief::test

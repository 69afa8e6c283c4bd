// Renders are a pure function of the scene, the resolution, the sample count and the seed:
// the same command with one worker thread or two (tiles finishing in another order) writes
// bit-identical EXR pixels, and so does running it again. A different seed must change
// the image, so the comparison is not vacuous.
#include <gtest/gtest.h>

#include <cstring>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

Image renderDefault(const TempDir& dir, const std::string& name,
                    const std::vector<std::string>& extra) {
  const std::string out = (dir / name).string();
  if (!renderSmallDefault(out, extra)) return {};
  return readImage(out);
}

TEST(Determinism, ThreadCountDoesNotChangeThePixels) {
  TempDir dir("relief-determinism");
  const Image one = renderDefault(dir, "one.exr", {"--threads", "1"});
  const Image two = renderDefault(dir, "two.exr", {"--threads", "2"});
  const Image again = renderDefault(dir, "again.exr", {"--threads", "2"});
  ASSERT_EQ(one.width, 48);
  ASSERT_EQ(one.height, 32);
  ASSERT_EQ(one.channels.size(), 14u + kSurfaceChannels.size());
  EXPECT_TRUE(bitIdentical(one, two))
      << differingValues(one, two) << " values differ between 1 and 2 threads";
  EXPECT_TRUE(bitIdentical(two, again))
      << differingValues(two, again) << " values differ between two runs";

  // The image is not trivially constant, and another seed gives other noise.
  const Image seeded = renderDefault(dir, "seeded.exr", {"--threads", "2", "--seed", "99"});
  ASSERT_EQ(seeded.pixels.size(), one.pixels.size());
  EXPECT_GT(differingValues(one, seeded), one.pixels.size() / 20)
      << "--seed should change the samples";
}

}  // namespace
}  // namespace relief::test

// core/hash.h and core/format.h: the published FNV-1a vectors, the stored basis kept for the
// cache names and case hashes already on disk, and printf into strings of any length.
#include <gtest/gtest.h>

#include <string>

#include "core/format.h"
#include "core/hash.h"
#include "regress/suite.h"
#include "textures/textures.h"

namespace relief {

TEST(Hash, Fnv1aGivesThePublishedVectors) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  // Chained calls hash the concatenation.
  EXPECT_EQ(fnv1a64("ef", fnv1a64("reli")), fnv1a64("relief"));
}

TEST(Hash, StoredNamesKeepTheBasisTheyWereWrittenWith) {
  // The value relief's cache names and regression-case hashes have always had for "relief"
  // (computed with the historic basis): changing it would orphan every cache entry and make
  // every stored reference stale.
  EXPECT_EQ(hexHash("relief"), "40e4d004fc742526");
  EXPECT_EQ(regress::hashHex("relief"), "40e4d004fc742526");
  EXPECT_EQ(pixelChecksum("relief", 6), "40e4d004fc742526");
  EXPECT_EQ(hex64(0x00ab), "00000000000000ab");
}

TEST(Format, FormatsNumbersAndStringsOfAnyLength) {
  EXPECT_EQ(formatString("%d px, %.2f", 3, 0.125), "3 px, 0.12");
  const std::string longText(1000, 'x');
  EXPECT_EQ(formatString("[%s]", longText.c_str()), "[" + longText + "]");
  EXPECT_EQ(exactNumber(0.1f), "0.100000001");
  EXPECT_EQ(std::stof(exactNumber(0.1f)), 0.1f);
}

}  // namespace relief

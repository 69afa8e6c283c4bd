// compare.exr and compare.html, the outputs `relief compare` writes beside compare.png: the
// layered EXR must hold every method's channels, bit for bit those of the method's own EXR;
// the page must be self-contained (no placeholder left, nothing fetched), embed every method's
// pixels as the half floats of its render, and show exactly compare.json's figures. The pieces
// (layered writer, base64, half floats, mismatch classes) are checked directly too.
#include <Imath/half.h>
#include <gtest/gtest.h>

#include <cstring>
#include <regex>

#include "compare/compare_outputs_helpers.h"
#include "compare/compare_page.h"
#include "compare/layered_exr.h"
#include "compare/metrics.h"
#include "image/image_io.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

Image rampImage(int w, int h, const std::vector<std::string>& channels, float offset) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  img.pixels.resize(size_t(w) * h * channels.size());
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = offset + 0.37f * float(i);
  return img;
}

// Every channel of `layer` in `stack` equals the one of the same name in `image`, exactly.
void expectLayerEquals(const Image& stack, const std::string& layer, const Image& image) {
  ASSERT_EQ(stack.width, image.width);
  ASSERT_EQ(stack.height, image.height);
  for (size_t c = 0; c < image.channels.size(); ++c) {
    const int s = stack.channelIndex(layer + "." + image.channels[c]);
    ASSERT_GE(s, 0) << layer << "." << image.channels[c] << " missing";
    int64_t differ = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const float a = stack.at(x, y, s), b = image.at(x, y, int(c));
        differ += std::memcmp(&a, &b, sizeof a) != 0;
      }
    EXPECT_EQ(differ, 0) << layer << "." << image.channels[c];
  }
}

TEST(LayeredExr, HoldsEveryImageUnderItsLayerName) {
  TempDir dir("relief-layered");
  const Image a = rampImage(5, 3, {"R", "G", "B", "A"}, 0.0f);
  const Image b = rampImage(5, 3, {"R", "G", "B", "id"}, 100.0f);
  const std::string path = (dir / "stack.exr").string();
  writeLayeredExr({{"first", &a}, {"second", &b}}, path);
  const Image stack = readImage(path);
  EXPECT_EQ(stack.channels.size(), 8u);
  expectLayerEquals(stack, "first", a);
  expectLayerEquals(stack, "second", b);
  EXPECT_EQ(dir.fileNames(), std::vector<std::string>{"stack.exr"}) << "no temporary left";
}

TEST(LayeredExr, WritesTallImagesBandByBand) {
  // More rows than one band of the writer (64), and not a multiple of it.
  TempDir dir("relief-layered");
  const Image a = rampImage(7, 150, {"R", "G", "B"}, 0.0f);
  const Image b = rampImage(7, 150, {"R", "G", "B"}, 1000.0f);
  const std::string path = (dir / "tall.exr").string();
  writeLayeredExr({{"a", &a}, {"b", &b}}, path);
  const Image stack = readImage(path);
  expectLayerEquals(stack, "a", a);
  expectLayerEquals(stack, "b", b);
}

TEST(LayeredExr, RefusesBadLayers) {
  TempDir dir("relief-layered");
  const Image a = rampImage(5, 3, {"R", "G", "B"}, 0.0f), small = rampImage(4, 3, {"R"}, 0.0f);
  const std::string path = (dir / "stack.exr").string();
  EXPECT_THROW(writeLayeredExr({}, path), std::invalid_argument);
  EXPECT_THROW(writeLayeredExr({{"a", &a}, {"a", &a}}, path), std::invalid_argument);
  EXPECT_THROW(writeLayeredExr({{"a.b", &a}}, path), std::invalid_argument);
  EXPECT_THROW(writeLayeredExr({{"a", &a}, {"b", &small}}, path), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
}

TEST(ComparePageParts, Base64MatchesRfc4648) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64(std::string("\xff\x00\x80", 3)), "/wCA");
}

TEST(ComparePageParts, HalfRgbIsLittleEndianRgbInPixelOrder) {
  Image img = rampImage(2, 1, {"A", "B", "G", "R"}, 0.0f);
  img.pixels = {9, 0.5f, -2, 1, 9, 65504, 0, 0.25f};  // pixel 0: R 1, G -2, B 0.5
  const std::string bytes = halfRgb(img);
  ASSERT_EQ(bytes.size(), 12u);
  auto at = [&](size_t i) {
    return uint16_t(uint8_t(bytes[2 * i]) | uint8_t(bytes[2 * i + 1]) << 8);
  };
  EXPECT_EQ(at(0), 0x3c00);  // 1
  EXPECT_EQ(at(1), 0xc000);  // -2
  EXPECT_EQ(at(2), 0x3800);  // 0.5
  EXPECT_EQ(at(3), 0x3400);  // 0.25
  EXPECT_EQ(at(4), 0x0000);
  EXPECT_EQ(at(5), 0x7bff);  // 65504, the largest half
  EXPECT_THROW(halfRgb(rampImage(1, 1, {"R", "G"}, 0.0f)), std::invalid_argument);
}

TEST(ComparePageParts, MismatchClassesTellWhichSideSeesASurface) {
  // Coverage only (no surface channels): 1 reference only, 2 test only.
  Image ref = rampImage(3, 1, {"R", "G", "B", "A"}, 0.0f), test = ref;
  const float refA[3] = {1, 0, 1}, testA[3] = {0, 1, 1};
  for (int x = 0; x < 3; ++x) {
    ref.at(x, 0, 3) = refA[x];
    test.at(x, 0, 3) = testA[x];
  }
  EXPECT_EQ(mismatchClasses(ref, test), (std::vector<uint8_t>{1, 2, 0}));
  EXPECT_EQ(mismatchClasses(ref, ref), (std::vector<uint8_t>{0, 0, 0}));
}

TEST_F(CompareOutputs, CompareExrHoldsEveryMethodAsItsOwnExr) {
  const fs::path out = runCompare();
  const Image stack = readImage((out / "compare.exr").string());
  size_t channels = 0;
  for (const char* method : kPageMethods) {
    SCOPED_TRACE(method);
    const Image own = readImage((out / (std::string(method) + ".exr")).string());
    ASSERT_GE(own.channelIndex("R"), 0);
    ASSERT_GE(own.channelIndex("A"), 0);
    channels += own.channels.size();
    expectLayerEquals(stack, method, own);
  }
  EXPECT_EQ(stack.channels.size(), channels) << "nothing but the methods' channels";
}

TEST_F(CompareOutputs, ComparePageEmbedsEveryMethodAndCompareJsonsFigures) {
  const fs::path out = runCompare();
  const std::string html = readFileBytes(out / "compare.html");
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.find("{{"), std::string::npos) << "a placeholder left unfilled";
  // Self-contained: nothing loaded from elsewhere.
  for (const char* ref : {"src=\"", "href=\"http", "fetch(", "XMLHttpRequest"})
    EXPECT_EQ(html.find(ref), std::string::npos) << ref;
  const json figures = json::parse(readFileBytes(out / "compare.json"));
  const json data = pageData(html);
  EXPECT_EQ(data.at("figures"), figures);
  EXPECT_EQ(data.at("width"), 64);
  EXPECT_EQ(data.at("height"), 48);
  ASSERT_EQ(data.at("layers").size(), std::size(kPageMethods));
  for (size_t i = 0; i < std::size(kPageMethods); ++i) {
    const json& layer = data["layers"][i];
    SCOPED_TRACE(kPageMethods[i]);
    EXPECT_EQ(layer.at("name"), kPageMethods[i]);
    const Image own = readImage((out / (std::string(kPageMethods[i]) + ".exr")).string());
    EXPECT_EQ(layer.at("rgb"), base64(halfRgb(own)));
    // The reference has no maps against itself; every other method has both.
    EXPECT_EQ(layer.at("flip").is_null(), i == 0);
    EXPECT_EQ(layer.at("mismatch").is_null(), i == 0);
    if (i > 0) EXPECT_EQ(layer["flip"].get<std::string>().size(), size_t(64 * 48 + 2) / 3 * 4);
  }
  // The table: one cell per method and figure, holding compare.json's value exactly.
  const std::regex cell("<td data-run=\"([^\"]*)\" data-key=\"([^\"]*)\" data-value=\"([^\"]*)\">");
  size_t cells = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), cell); it != std::sregex_iterator();
       ++it, ++cells) {
    const std::string run = (*it)[1], key = (*it)[2];
    EXPECT_EQ(json::parse((*it)[3].str()), figures.at("methods").at(run).at(key))
        << run << " " << key;
  }
  size_t expected = 0;
  for (const auto& [name, entry] : figures.at("methods").items()) expected += entry.size();
  EXPECT_EQ(cells, expected);
  EXPECT_GT(expected, 4u * 20);
}

TEST_F(CompareOutputs, PageSizeEstimateIsThePagesSize) {
  const fs::path out = runCompare();
  const double actual = double(fs::file_size(out / "compare.html"));
  const Image none = readImage((out / "none.exr").string());
  // displacement and three methods
  const double estimate = double(comparePageBytes(none.width, none.height, 4));
  // Never under (the budget must hold); at 64×48 the page's fixed part weighs, so within 25%.
  EXPECT_GE(estimate, actual);
  EXPECT_LE(estimate, 1.25 * actual);
}

TEST_F(CompareOutputs, APageOverTheBudgetIsNotWrittenAndNoOldOneIsLeft) {
  const fs::path out = runCompare();
  ASSERT_TRUE(fs::exists(out / "compare.html"));
  const std::string scene = (dir_ / "ball.json").string();
  const ProcessResult r =
      compare(scene, out.string(), {"--methods", "none,bump,normal", "--page-budget", "0.1"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_FALSE(fs::exists(out / "compare.html")) << "a page from the run before was left";
  EXPECT_NE(r.err.find("compare.html not written"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--page-budget"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "compare.exr"));
  EXPECT_TRUE(fs::exists(out / "compare.json"));
}

}  // namespace
}  // namespace relief::test

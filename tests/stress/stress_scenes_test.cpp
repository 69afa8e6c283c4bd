// The stress scenes (scenes/stress/) rendered small, with every relief method and the fixes of
// step 6 switched off, on alone and at relief's defaults:
//  * no NaN or Inf in any render with any setting;
//  * grazing.json: with flip_invalid (or the microfacet model) no black pixels where the
//    displacement reference is lit, while the textbook methods (every fix off) have many;
//  * each fix moves the statistic of the image it targets in the expected direction: the
//    black pixels of steep normals (valid_reflection), the light the bump terminator lets
//    through (the two shadowing terms, which only darken), the light that leaks onto a plane
//    lit from below its horizon (leak_guard).
// The shadow terminator (render.shadow_terminator) has its own test in
// tests/render/shadow_terminator_test.cpp; white furnace and chi-square tests of the
// fixes live in tests/materials/.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "compare/metrics.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

const char* const kScenes[] = {
    "grazing",       "bump-terminator", "shadow-terminator", "steep-normals", "mirrored-uv",
    "degenerate-uv", "minified",        "self-intersection", "uv-seam",       "light-leak"};

// Relief options for every relief plugin, as scenes/studies/failure-modes.json names them.
json allOff() {
  return {{"model", "classic"},
          {"flip_invalid", false},
          {"terminator", "none"},
          {"valid_reflection", false},
          {"leak_guard", false}};
}
json onlyFix(const std::string& option, const json& value) {
  json o = allOff();
  o[option] = value;
  return o;
}

struct Setting {
  std::string name;
  json relief;  // set as the options of every relief plugin; null = defaults
};

const std::vector<Setting>& settings() {
  static const std::vector<Setting> all = {{"off", allOff()},
                                           {"flip_invalid", onlyFix("flip_invalid", true)},
                                           {"valid_reflection", onlyFix("valid_reflection", true)},
                                           {"leak_guard", onlyFix("leak_guard", true)},
                                           {"terminator_chiang", onlyFix("terminator", "chiang")},
                                           {"terminator_conty", onlyFix("terminator", "conty")},
                                           {"microfacet", json{{"model", "microfacet"}}},
                                           {"defaults", nullptr}};
  return all;
}

const Setting& setting(const std::string& name) {
  for (const auto& s : settings())
    if (s.name == name) return s;
  throw std::logic_error("no setting " + name);
}

json readStressScene(const std::string& name) {
  std::ifstream in(sourcePath("scenes/stress/" + name + ".json"));
  return json::parse(in);
}

// Renders a stress scene at w×h, spp with `method` and the relief options of `s`.
Image renderStress(const std::string& name, ReliefMethod method, const Setting& s, int w, int h,
                   int spp) {
  json scene = readStressScene(name);
  if (!s.relief.is_null())
    for (auto& [key, material] : scene["materials"].items())
      if (material.contains("relief")) {
        for (const char* method : {"bump", "normal", "parallax", "pom"})
          material["relief"][method] = s.relief;
      }
  SceneOverrides overrides;
  overrides.width = w;
  overrides.height = h;
  overrides.spp = spp;
  overrides.relief = method;
  const std::string path = sourcePath("scenes/stress/" + name + ".json");
  Scene loaded = loadSceneJson(scene, path, sourcePath("scenes/stress"), overrides);
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(loaded, options);
  return renderer.render(nullptr);
}

int64_t nonFinitePixels(const Image& img) {
  int64_t count = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      bool bad = false;
      for (const char* c : {"R", "G", "B", "A"}) bad |= !std::isfinite(channel(img, x, y, c));
      count += bad;
    }
  return count;
}

TEST(StressScenes, NoNanOrInfWithAnyMethodOrSetting) {
  for (const char* name : kScenes) {
    for (ReliefMethod method : allReliefMethods()) {
      const bool hasOptions = method != ReliefMethod::None && method != ReliefMethod::Displacement;
      for (const auto& s : settings()) {
        if (!hasOptions && s.name != "defaults") continue;
        const Image img = renderStress(name, method, s, 40, 30, 4);
        EXPECT_EQ(nonFinitePixels(img), 0)
            << name << " " << reliefMethodName(method) << " " << s.name;
      }
    }
  }
}

// The same view at one size: a displacement reference and each method's errors against it.
class StressFigures : public ::testing::Test {
 protected:
  static constexpr int kW = 96, kH = 72, kSpp = 16;
  static const Image& reference(const std::string& scene) {
    static std::map<std::string, Image> cache;
    auto it = cache.find(scene);
    if (it == cache.end())
      it = cache
               .emplace(scene, renderStress(scene, ReliefMethod::Displacement, setting("defaults"),
                                            kW, kH, kSpp))
               .first;
    return it->second;
  }
  static ImageErrors errors(const std::string& scene, ReliefMethod method,
                            const std::string& settingName) {
    const ImageErrors e = compareImages(
        reference(scene), renderStress(scene, method, setting(settingName), kW, kH, kSpp));
    std::printf("%-16s %-6s %-18s black %5lld  nan %lld  rmse %.4f  energy %.4f\n", scene.c_str(),
                reliefMethodName(method), settingName.c_str(),
                static_cast<long long>(e.blackPixels), static_cast<long long>(e.nanPixels), e.rmse,
                e.energy);
    return e;
  }
};

TEST_F(StressFigures, GrazingViewHasNoBlackPixelsWithFlipInvalidOrMicrofacet) {
  for (ReliefMethod method : {ReliefMethod::Bump, ReliefMethod::Normal}) {
    const ImageErrors off = errors("grazing", method, "off");
    EXPECT_GT(off.blackPixels, 50) << "the stress scene must show the failure without the fix";
    EXPECT_EQ(errors("grazing", method, "flip_invalid").blackPixels, 0);
    EXPECT_EQ(errors("grazing", method, "microfacet").blackPixels, 0);
    EXPECT_EQ(errors("grazing", method, "defaults").blackPixels, 0);
  }
}

TEST_F(StressFigures, ValidReflectionRemovesBlackPixelsOfSteepNormals) {
  for (ReliefMethod method : {ReliefMethod::Bump, ReliefMethod::Normal}) {
    const int64_t off = errors("steep-normals", method, "off").blackPixels;
    const int64_t on = errors("steep-normals", method, "valid_reflection").blackPixels;
    EXPECT_GT(off, 50);
    EXPECT_LT(on, off / 2) << reliefMethodName(method);
  }
}

TEST_F(StressFigures, TerminatorShadowingOnlyDarkensTheBumpTerminator) {
  // Both terms multiply the response by a factor in [0, 1] that falls toward the smooth
  // surface's horizon, so the terminator region darkens: the image's energy falls, and it
  // falls by more than noise (same seed and sampler, so the renders differ by the factor).
  for (ReliefMethod method : {ReliefMethod::Bump, ReliefMethod::Normal}) {
    const double off = errors("bump-terminator", method, "off").energy;
    for (const char* fix : {"terminator_chiang", "terminator_conty"}) {
      const double on = errors("bump-terminator", method, fix).energy;
      EXPECT_LT(on, off - 1e-3) << reliefMethodName(method) << " " << fix;
    }
  }
}

TEST_F(StressFigures, LeakGuardStopsLightFromBelowTheHorizon) {
  // light-leak.json: the sun is below the plane's horizon, so the displaced surface only sees
  // the sky. Perturbed normals tilted toward the sun light the top side unless the guard
  // refuses light from below the smooth surface; with it the image has the reference's energy.
  for (ReliefMethod method : {ReliefMethod::Bump, ReliefMethod::Normal}) {
    const ImageErrors off = errors("light-leak", method, "off");
    const ImageErrors on = errors("light-leak", method, "leak_guard");
    EXPECT_GT(off.energy, 1.05) << reliefMethodName(method) << ": the leak must show without it";
    // Measured 1.2-1.3% darker than the reference: the guard also refuses the sky between the
    // smooth surface's horizon and the tilted normal's, which the displaced bumps do see.
    EXPECT_LT(std::fabs(on.energy - 1.0), 0.03) << reliefMethodName(method);
    EXPECT_LT(on.rmse, off.rmse / 2) << reliefMethodName(method);
  }
}

}  // namespace
}  // namespace relief::test

// The fixes of shared/normal_fixes.h through the `bump` and `normalmap` plugins: the options
// are read (and bad values rejected), the defaults flip a normal that faces away from the
// viewer while all-off keeps it, the white furnace holds with every setting and the microfacet
// model samples its pdf.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "shared/normal_fixes.h"
#include "support/bsdf_harness.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

const json kAllOff = {{"flip_invalid", false},
                      {"terminator", "none"},
                      {"valid_reflection", false},
                      {"leak_guard", false}};

class PluginFixesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"bump", "normalmap", "diffuse"})
      if (!loadTestPlugin(name)) FAIL() << name << ".so not built in " RELIEF_TEST_PLUGIN_DIR;
    // A steep ramp, h = 0.8 u: the bumped normal is tilted 38.7° toward −u.
    context_.addHeight("ramp",
                       std::make_unique<FunctionHeight>(
                           [](double u, double) { return 0.8 * u; },
                           [](double, double) { return glm::dvec2(0.8, 0.0); }, 0.01f, "ramp"));
  }
  const Material& bump(const json& options, const json& material = {{"type", "probe"}}) {
    json spec = {{"type", "bump"}, {"height", "ramp"}, {"material", material}};
    spec.update(options);
    return *context_.create(spec);
  }
  const Material& normalmap(const json& options, const json& material = {{"type", "probe"}}) {
    // The same tilt as the ramp, as a constant tangent-space texel.
    const vec3 n = glm::normalize(vec3(-0.8f, 0.0f, 1.0f));
    json spec = {{"type", "normalmap"},
                 {"normals", {0.5f * (n.x + 1), 0.5f * (n.y + 1), 0.5f * (n.z + 1)}},
                 {"material", material}};
    spec.update(options);
    return *context_.create(spec);
  }
  TestContext context_;
  Arena arena_;
};

TEST_F(PluginFixesTest, OptionsAreReadAndBadValuesRejected) {
  for (const char* type : {"bump", "normalmap"}) {
    SCOPED_TRACE(type);
    auto make = [&](const json& o) {
      return std::string(type) == "bump" ? &bump(o) : &normalmap(o);
    };
    EXPECT_NO_THROW(make(kAllOff));
    EXPECT_NO_THROW(make({{"model", "microfacet"}, {"tangent_facet", "same"}}));
    EXPECT_NO_THROW(make({{"terminator", "conty"}}));
    EXPECT_THROW(make({{"model", "fancy"}}), InputError);
    EXPECT_THROW(make({{"terminator", "soft"}}), InputError);
    EXPECT_THROW(make({{"flip_invalid", 1}}), InputError);
  }
}

TEST_F(PluginFixesTest, DefaultsFlipANormalThatFacesAwayAndAllOffKeepsIt) {
  ShadingPoint sp = planePoint(vec2(0.5f), 1.0f, 1.0f, 0.001f);
  sp.wo = glm::normalize(vec3(1.0f, 0.0f, 0.2f));  // grazing, on the side the ramp faces away
  sp.frontFace = true;
  for (bool isBump : {true, false}) {
    SCOPED_TRACE(isBump ? "bump" : "normalmap");
    const Material& off = isBump ? bump(kAllOff) : normalmap(kAllOff);
    const Material& defaults = isBump ? bump(json::object()) : normalmap(json::object());
    const vec3 kept = shadedNormal(off, sp), fixed = shadedNormal(defaults, sp);
    EXPECT_LT(glm::dot(kept, sp.wo), 0.0f);  // the classic artefact, documented
    EXPECT_GT(glm::dot(fixed, sp.wo), 0.0f);
    EXPECT_TRUE(isFinite(fixed));
  }
}

TEST_F(PluginFixesTest, WhiteFurnaceThroughThePluginsWithEverySetting) {
  // Diffuse albedo 1 under the 38.7° ramp: energy ≤ 1 + 1% with each of the 24 classic
  // combinations and both microfacet variants; the microfacet model within 2% of 1 (the
  // unperturbed white diffuse).
  const json white = {{"type", "diffuse"}, {"color", 1.0}};
  std::vector<json> settings;
  for (bool flip : {false, true})
    for (const char* terminator : {"none", "conty", "chiang"})
      for (bool valid : {false, true})
        for (bool leak : {false, true})
          settings.push_back({{"flip_invalid", flip},
                              {"terminator", terminator},
                              {"valid_reflection", valid},
                              {"leak_guard", leak}});
  settings.push_back({{"model", "microfacet"}});
  settings.push_back({{"model", "microfacet"}, {"tangent_facet", "same"}});
  for (const json& s : settings) {
    for (bool isBump : {true, false}) {
      const Material& m = isBump ? bump(s, white) : normalmap(s, white);
      const bool microfacet = s.value("model", "classic") == "microfacet";
      for (float view : {0.0f, 45.0f, 80.0f}) {
        for (float azimuth : {0.0f, 180.0f}) {
          ShadingPoint sp = planePoint(vec2(0.5f), 1.0f, 1.0f, 0.001f);
          sp.wo = directionFromAngles(view, azimuth);
          sp.frontFace = true;
          const Bsdf* b = m.bsdf(sp, arena_);
          ASSERT_NE(b, nullptr);
          const AlbedoEstimate a = estimateAlbedo(*b, sp.wo, microfacet ? 60000 : 4000, 3);
          EXPECT_LE(a.mean.x - 3.0f * a.stdError.x, 1.01f)
              << (isBump ? "bump " : "normalmap ") << s.dump() << " view " << view;
          if (microfacet) EXPECT_NEAR(a.mean.x, 1.0f, 0.02f) << s.dump() << " view " << view;
          arena_.reset();
        }
      }
    }
  }
}

TEST_F(PluginFixesTest, MicrofacetModelSamplesItsPdf) {
  const json white = {{"type", "diffuse"}, {"color", 0.8}};
  ShadingPoint sp = planePoint(vec2(0.5f), 1.0f, 1.0f, 0.001f);
  sp.wo = directionFromAngles(50.0f, 180.0f);
  sp.frontFace = true;
  ChiSquareOptions options;
  options.testCount = 2;
  options.samples = 100000;
  for (bool isBump : {true, false}) {
    const Material& m = isBump ? bump({{"model", "microfacet"}}, white)
                               : normalmap({{"model", "microfacet"}}, white);
    const Bsdf* b = m.bsdf(sp, arena_);
    ASSERT_NE(b, nullptr);
    EXPECT_NE(dynamic_cast<const mfnm::MicrofacetNormalBsdf*>(b), nullptr);
    const ChiSquareResult chi = chiSquareTest(*b, sp.wo, options);
    EXPECT_TRUE(chi.passed) << chi.message;
    arena_.reset();
  }
}

}  // namespace
}  // namespace relief::test

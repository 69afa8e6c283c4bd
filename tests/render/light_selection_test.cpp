// Choosing a light for next-event estimation by what it contributes at the shading point
// (LightSet::chooseFrom, pmfFrom), on the flagship's lights: a low sun and a constant sky.
//  * pmfFrom sums to 1 over the lights, and is the mixture the header documents:
//    kPowerShare × (the power pmf) + the rest × (each light's irradiance over their sum);
//  * a surface facing the sun picks it in proportion to E·cosθ against the sky's π·L; one
//    facing away still keeps the power share for the sun (no light is ever left out) and
//    gives the rest to the sky;
//  * the choices follow pmfFrom (Pearson's chi-square over the lights), and chooseFrom's pmf
//    is pmfFrom of the light it returns;
//  * a light that cannot estimate its contribution (an emissive mesh) makes the set choose by
//    power, as before.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "geometry/scene_geometry.h"
#include "render/lights.h"
#include "render/renderer.h"
#include "support/bsdf_harness.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

json sunAndSky() {
  return {{"render", {{"width", 8}, {"height", 8}, {"spp", 1}}},
          {"materials", {{"grey", {{"type", "diffuse"}, {"color", 0.5}}}}},
          {"lights",
           json::array({{{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", 3.0}},
                        {{"type", "environment"}, {"radiance", 0.2}}})},
          {"objects", json::array({{{"type", "plane"}, {"size", 4}, {"material", "grey"}}})}};
}

TEST(LightSelection, ByContributionAtThePointWithAPowerShare) {
  TempDir dir("relief-lightchoice");
  const Scene scene = loadScene(writeSceneFile(dir / "scene.json", sunAndSky()));
  SceneGeometry geometry(scene, makeCamera(scene));
  LightSet lights(scene, geometry);
  ASSERT_EQ(lights.size(), 2u);
  const size_t sun = lights.light(0).isDelta() ? 0 : 1, sky = 1 - sun;
  const float s = LightSet::kPowerShare;
  const glm::vec3 p(0.1f, 0.0f, -0.2f);
  // Facing up, tilted by 60°: the sun gives 3·cos60° = 1.5, the sky π·0.2.
  const glm::vec3 tilted(std::sin(kPi / 3), std::cos(kPi / 3), 0.0f);
  for (const glm::vec3& n : {glm::vec3(0, 1, 0), tilted, glm::vec3(0, -1, 0), glm::vec3(0)}) {
    SCOPED_TRACE(testing::Message() << "n = (" << n.x << ", " << n.y << ", " << n.z << ")");
    const float cosSun = n == glm::vec3(0) ? 1.0f : std::max(0.0f, n.y);
    const double eSun = 3.0 * cosSun, eSky = kPi * 0.2;
    const double want = s * lights.pmf(sun) + (1 - s) * eSun / (eSun + eSky);
    EXPECT_NEAR(lights.pmfFrom(p, n, sun), want, 1e-5);
    EXPECT_NEAR(lights.pmfFrom(p, n, sun) + lights.pmfFrom(p, n, sky), 1.0, 1e-6);
    EXPECT_GT(lights.pmfFrom(p, n, sun), 0.0f);  // also facing away
  }
  // Facing away from the sun: all but the power share goes to the sky.
  EXPECT_NEAR(lights.pmfFrom(p, glm::vec3(0, -1, 0), sky), 1 - s * lights.pmf(sun), 1e-6);

  // The choices follow pmfFrom, and report it.
  const int samples = 200000;
  Pcg32 rng(5);
  for (const glm::vec3& n : {tilted, glm::vec3(0, -1, 0)}) {
    std::vector<double> observed(2, 0.0), expected(2, 0.0);
    int pmfWrong = 0;
    for (int k = 0; k < samples; ++k) {
      float pmf = 0;
      size_t index = 99;
      const Light* light = lights.chooseFrom(p, n, rng.next2().x, &pmf, &index);
      ASSERT_NE(light, nullptr);
      ASSERT_LT(index, 2u);
      EXPECT_EQ(light, &lights.light(index));
      if (std::abs(pmf - lights.pmfFrom(p, n, index)) > 1e-6f) ++pmfWrong;
      observed[index] += 1;
    }
    for (size_t i = 0; i < 2; ++i) expected[i] = samples * double(lights.pmfFrom(p, n, i));
    const PearsonTest t = pearsonChiSquare(observed, expected, 5, 0.01, 2);
    EXPECT_EQ(pmfWrong, 0);
    EXPECT_TRUE(t.passed) << "chi2 = " << t.statistic << ", p = " << t.pValue;
  }
}

TEST(LightSelection, AnEmissiveMeshMakesTheSetChooseByPower) {
  TempDir dir("relief-lightchoice");
  json s = sunAndSky();
  s["materials"]["lamp"] = {{"type", "emissive"}, {"radiance", {4.0, 4.0, 4.0}}};
  s["objects"].push_back(
      {{"type", "plane"}, {"size", 0.5}, {"position", {0, 2, 0}}, {"material", "lamp"}});
  const Scene scene = loadScene(writeSceneFile(dir / "scene.json", s));
  SceneGeometry geometry(scene, makeCamera(scene));
  LightSet lights(scene, geometry);
  ASSERT_EQ(lights.size(), 3u);
  for (size_t i = 0; i < lights.size(); ++i) {
    EXPECT_FLOAT_EQ(lights.pmfFrom(glm::vec3(0), glm::vec3(0, 1, 0), i), lights.pmf(i));
    EXPECT_FLOAT_EQ(lights.pmfFrom(glm::vec3(0), glm::vec3(0, -1, 0), i), lights.pmf(i));
  }
}

// Up to LightSet::kSampleEveryLight lights, next-event estimation samples each (probability
// 1 for the MIS weights); with more, it chooses one, and its probability is pmfFrom's.
TEST(LightSelection, FewLightsAreEachSampledManyAreChosen) {
  TempDir dir("relief-lightchoice");
  json s = sunAndSky();
  {
    const Scene scene = loadScene(writeSceneFile(dir / "few.json", s));
    SceneGeometry geometry(scene, makeCamera(scene));
    LightSet lights(scene, geometry);
    ASSERT_TRUE(lights.samplesEveryLight());
    for (size_t i = 0; i < lights.size(); ++i)
      EXPECT_EQ(lights.nextEventPmf(glm::vec3(0), glm::vec3(0, 1, 0), i), 1.0f);
  }
  for (int k = 0; k < 4; ++k)
    s["lights"].push_back(
        {{"type", "point"}, {"position", {k - 1.5, 1.0, 0.5}}, {"intensity", 0.5 + k}});
  const Scene scene = loadScene(writeSceneFile(dir / "many.json", s));
  SceneGeometry geometry(scene, makeCamera(scene));
  LightSet lights(scene, geometry);
  ASSERT_EQ(lights.size(), 6u);
  ASSERT_FALSE(lights.samplesEveryLight());
  double sum = 0;
  const glm::vec3 p(0.2f, 0.0f, 0.1f), n(0, 1, 0);
  for (size_t i = 0; i < lights.size(); ++i) {
    EXPECT_EQ(lights.nextEventPmf(p, n, i), lights.pmfFrom(p, n, i));
    sum += lights.pmfFrom(p, n, i);
  }
  EXPECT_NEAR(sum, 1.0, 1e-6);
}

}  // namespace
}  // namespace relief::test

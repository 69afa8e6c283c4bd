// Tests for the `normalmap` wrapper (materials/normalmap.cpp): decoding and conventions, the
// TBN frame (per-vertex tangents vs dP/du, handedness across a mirrored UV seam, Gram-Schmidt),
// object space, and degenerate input.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// The texel that stores the unit tangent-space normal n (the slides' R = ½(N_x + 1), kept in
// float here, so decoding is exact up to rounding).
vec4 encode(const vec3& n) {
  return vec4(0.5f * (glm::normalize(n) + 1.0f), 1.0f);
}

class NormalMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!loadTestPlugin("normalmap")) FAIL() << "normalmap.so not built in " RELIEF_TEST_PLUGIN_DIR;
  }

  // A normal map that is `texel` everywhere, wrapped around a probe.
  const Material& mapped(const vec4& texel, const json& extra = json::object()) {
    const std::string name = "map" + std::to_string(++textures_);
    context_.addTexture(name, std::make_unique<GridTexture>(texel));
    json spec = {{"type", "normalmap"},
                 {"normals", {{"test_texture", name}}},
                 {"material", {{"type", "probe"}}}};
    spec.update(extra);
    return *context_.create(spec);
  }

  // A glTF-style plane: u right, v down the image, so dP/dv = (0, −lv, 0) and the tangent
  // frame is T = x̂, B = ŷ, N = ẑ.
  static ShadingPoint gltfPlane(const vec2& uv = vec2(0.4f, 0.3f)) {
    return planePoint(uv, 1.5f, -0.75f, 0.002f);
  }

  TestContext context_;
  int textures_ = 0;
};

TEST_F(NormalMapTest, FlatMapLeavesTheNormalAlone) {
  const ShadingPoint sp = gltfPlane();
  EXPECT_EQ(shadedNormal(mapped(vec4(0.5f, 0.5f, 1.0f, 1.0f)), sp), sp.n);
  // The default map is flat too.
  const Material& byDefault =
      *context_.create({{"type", "normalmap"}, {"material", {{"type", "probe"}}}});
  EXPECT_EQ(shadedNormal(byDefault, sp), sp.n);

  // On a generic tilted surface with a per-vertex tangent: within 1e-7.
  ShadingPoint tilted = sp;
  tilted.n = tilted.ng = glm::normalize(vec3(0.3f, -0.5f, 0.8f));
  const Frame f = Frame::fromNormal(tilted.n);
  tilted.dpdu = f.toWorld(vec3(1.2f, 0.3f, 0.0f));
  tilted.dpdv = f.toWorld(vec3(0.1f, -0.8f, 0.0f));
  tilted.tangent = vec4(glm::normalize(tilted.dpdu + 0.1f * tilted.n), -1.0f);
  tilted.frame = Frame::fromNormalTangent(tilted.n, tilted.dpdu);
  EXPECT_LT(glm::length(shadedNormal(byDefault, tilted) - tilted.n), 1e-7f);
}

TEST_F(NormalMapTest, DecodesTangentSpaceWithConventionsAndScale) {
  const vec3 n(0.3f, 0.4f, std::sqrt(1.0f - 0.25f));
  const ShadingPoint sp = gltfPlane();
  auto expectNear = [](const vec3& a, const glm::dvec3& b) {
    EXPECT_LT(angleDegrees(glm::dvec3(a), glm::normalize(b)), 1e-4)
        << a.x << " " << a.y << " " << a.z;
  };
  expectNear(shadedNormal(mapped(encode(n)), sp), n);
  expectNear(shadedNormal(mapped(encode(n), {{"convention", "directx"}}), sp),
             glm::dvec3(n.x, -n.y, n.z));
  expectNear(shadedNormal(mapped(encode(n), {{"scale", 0.5}}), sp),
             glm::dvec3(0.5 * n.x, 0.5 * n.y, n.z));
  expectNear(shadedNormal(mapped(encode(n), {{"scale", 2.0}, {"convention", "directx"}}), sp),
             glm::dvec3(2.0 * n.x, -2.0 * n.y, n.z));
  // Decoding is linear (2c − 1, no sRGB): a texel of (0.75, 0.5, 1) is (0.5, 0, 1).
  expectNear(shadedNormal(mapped(vec4(0.75f, 0.5f, 1.0f, 1.0f)), sp), glm::dvec3(0.5, 0, 1));
  // The frame follows T and is orthonormal.
  Arena arena;
  const ProbeBsdf* probe = probeAt(mapped(encode(n)), sp, arena);
  ASSERT_NE(probe, nullptr);
  const Frame& fr = probe->seen.frame;
  EXPECT_EQ(fr.n, probe->seen.n);
  EXPECT_NEAR(glm::dot(fr.s, fr.n), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(glm::cross(fr.s, fr.t), fr.n), 1.0f, 1e-6f);
  EXPECT_GT(glm::dot(fr.s, vec3(1, 0, 0)), 0.9f);
}

TEST_F(NormalMapTest, PerVertexTangentWinsOverDpdu) {
  const vec3 n = glm::normalize(vec3(0.5f, 0.0f, 1.0f));  // tilted toward +T
  ShadingPoint sp = gltfPlane();
  sp.tangent = vec4(0, 1, 0, 1);  // T = +y: then B = N × T = −x
  EXPECT_LT(angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n)), sp)),
                         glm::normalize(glm::dvec3(0, 0.5, 1))),
            1e-4);
  // A tangent that is not perpendicular to N is Gram-Schmidt'ed against it.
  sp.tangent = vec4(0, 2.0f, 1.5f, 1);
  EXPECT_LT(angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n)), sp)),
                         glm::normalize(glm::dvec3(0, 0.5, 1))),
            1e-4);
  // A tangent along N is useless: dP/du takes over.
  sp.tangent = vec4(0, 0, 1, 1);
  EXPECT_LT(angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n)), sp)),
                         glm::normalize(glm::dvec3(0.5, 0, 1))),
            1e-4);
}

TEST_F(NormalMapTest, MirroredUvIslandHasNoSeam) {
  // Two triangles meet at a seam; the right one's UV island is mirrored in u (dP/du reversed)
  // and shares the same normal-map texels. A texel tilted toward +Y (toward decreasing v,
  // which is the same world direction on both sides) must give the same world normal.
  const vec3 tilted = glm::normalize(vec3(0.0f, 0.8f, 1.0f));
  const Material& material = mapped(encode(tilted));
  ShadingPoint left = gltfPlane(), right = gltfPlane();
  right.dpdu = -left.dpdu;
  right.frame = Frame::fromNormalTangent(right.n, right.dpdu);

  // (a) Tangents from dP/du, handedness from dP/dv.
  const vec3 nLeft = shadedNormal(material, left), nRight = shadedNormal(material, right);
  EXPECT_LT(angleDegrees(nLeft, nRight), 1e-5);
  EXPECT_LT(angleDegrees(glm::dvec3(nLeft), glm::dvec3(tilted)), 1e-4);

  // (b) Per-vertex tangents with w = ±1, as glTF / MikkTSpace supply them.
  left.tangent = vec4(1, 0, 0, 1);
  right.tangent = vec4(-1, 0, 0, -1);
  EXPECT_LT(angleDegrees(shadedNormal(material, left), shadedNormal(material, right)), 1e-5);
  EXPECT_LT(angleDegrees(glm::dvec3(shadedNormal(material, left)), glm::dvec3(tilted)), 1e-4);

  // The check has teeth: ignoring the handedness (w = +1 on the mirrored side) opens a seam.
  right.tangent.w = 1;
  EXPECT_GT(angleDegrees(shadedNormal(material, left), shadedNormal(material, right)), 60.0);

  // The same with the brief's plane (dP/dv = +ŷ, so B = −ŷ there): still seamless.
  ShadingPoint up = planePoint(vec2(0.4f, 0.3f), 1.0f, 1.0f);
  ShadingPoint upMirrored = up;
  upMirrored.dpdu = -up.dpdu;
  EXPECT_LT(angleDegrees(shadedNormal(material, up), shadedNormal(material, upMirrored)), 1e-5);
  EXPECT_LT(shadedNormal(material, up).y, 0.0f);  // +Y in the map = toward decreasing v
}

TEST_F(NormalMapTest, ObjectSpace) {
  const vec3 n = glm::normalize(vec3(0.6f, -0.2f, 0.7f));
  const ShadingPoint sp = gltfPlane();
  EXPECT_LT(angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n), {{"space", "object"}}), sp)),
                         glm::dvec3(n)),
            1e-4);
  // Independent of the tangent frame.
  ShadingPoint rotated = sp;
  rotated.dpdu = vec3(0, 1, 0);
  rotated.tangent = vec4(0, -1, 0, -1);
  EXPECT_LT(
      angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n), {{"space", "object"}}), rotated)),
                   glm::dvec3(n)),
      1e-4);
  // Put on the winding side of sp.n.
  ShadingPoint flipped = sp;
  flipped.n = flipped.ng = -sp.n;
  flipped.frame = Frame::fromNormalTangent(flipped.n, flipped.dpdu);
  EXPECT_LT(
      angleDegrees(glm::dvec3(shadedNormal(mapped(encode(n), {{"space", "object"}}), flipped)),
                   -glm::dvec3(n)),
      1e-4);
}

TEST_F(NormalMapTest, LookupsUseTheFootprint) {
  context_.addTexture("probe", std::make_unique<GridTexture>(vec4(0.5f, 0.5f, 1.0f, 1.0f)));
  const Material& material = *context_.create({{"type", "normalmap"},
                                               {"normals", {{"test_texture", "probe"}}},
                                               {"material", {{"type", "probe"}}}});
  const auto* texture = dynamic_cast<const GridTexture*>(
      context_.texture({{"test_texture", "probe"}}, false, "test"));
  ShadingPoint sp = gltfPlane();
  sp.dudy = 0.003f;
  shadedNormal(material, sp);
  EXPECT_EQ(texture->lastDuvdx, sp.duvdx());
  EXPECT_EQ(texture->lastDuvdy, sp.duvdy());
  sp.dvdx = NAN;
  shadedNormal(material, sp);
  EXPECT_EQ(texture->lastDuvdx, vec2(0));
  EXPECT_EQ(texture->lastDuvdy, vec2(0));
}

TEST_F(NormalMapTest, DegenerateInputGivesFiniteNormals) {
  const vec3 n = glm::normalize(vec3(0.4f, 0.3f, 1.0f));
  const Material& material = mapped(encode(n));
  auto finiteUnit = [](const vec3& v) {
    return isFinite(v) && std::fabs(glm::length(v) - 1.0f) < 1e-5f;
  };
  ShadingPoint sp = gltfPlane();
  for (const vec3& dpdu : {vec3(0), vec3(0, 0, 2), vec3(NAN, 0, 0), vec3(INFINITY, 1, 0)}) {
    sp.dpdu = dpdu;
    const vec3 m = shadedNormal(material, sp);
    EXPECT_TRUE(finiteUnit(m)) << dpdu.x << " " << dpdu.y << " " << dpdu.z;
    // The fallback frame is arbitrary but still a tangent frame: the tilt is kept.
    EXPECT_NEAR(angleDegrees(m, sp.n), angleDegrees(n, vec3(0, 0, 1)), 1e-3);
  }
  // A NaN tangent with a good dP/du: dP/du is used.
  sp = gltfPlane();
  sp.tangent = vec4(NAN, 0, 0, 1);
  EXPECT_LT(angleDegrees(shadedNormal(material, sp), shadedNormal(material, gltfPlane())), 1e-5);
  // NaN UV derivatives.
  sp = gltfPlane();
  sp.dudx = sp.dvdy = NAN;
  EXPECT_TRUE(finiteUnit(shadedNormal(material, sp)));
  // A texel that decodes to zero: sp.n.
  EXPECT_EQ(shadedNormal(mapped(vec4(0.5f, 0.5f, 0.5f, 1.0f)), gltfPlane()), vec3(0, 0, 1));
  // A NaN texel: sp.n.
  EXPECT_EQ(shadedNormal(mapped(vec4(NAN, 0.5f, 1.0f, 1.0f)), gltfPlane()), vec3(0, 0, 1));

  // No UVs: passed through unchanged, warned once naming the object.
  sp = gltfPlane();
  sp.hasUV = false;
  sp.objectId = 43;
  ::testing::internal::CaptureStderr();
  Arena arena;
  const ProbeBsdf* probe = probeAt(material, sp, arena);
  probeAt(material, sp, arena);
  const std::string warning = ::testing::internal::GetCapturedStderr();
  ASSERT_NE(probe, nullptr);
  EXPECT_EQ(probe->seen.n, sp.n);
  EXPECT_EQ(probe->seen.frame.s, sp.frame.s);
  EXPECT_NE(warning.find("object 43"), std::string::npos) << warning;
  EXPECT_EQ(warning.find("object 43", warning.find("object 43") + 1), std::string::npos)
      << "warned twice: " << warning;
}

TEST_F(NormalMapTest, ForwardsEmission) {
  const Material& material = *context_.create(
      {{"type", "normalmap"}, {"material", {{"type", "probe"}, {"emission", {4, 5, 6}}}}});
  EXPECT_TRUE(material.isEmissive());
  EXPECT_EQ(material.emission(gltfPlane()), Color(4, 5, 6));
  EXPECT_EQ(material.averageEmission(), Color(4, 5, 6));
}

TEST_F(NormalMapTest, RejectsBadParameters) {
  EXPECT_THROW(context_.create({{"type", "normalmap"}}), InputError);
  EXPECT_THROW(mapped(vec4(0.5f), {{"convention", "vulkan"}}), InputError);
  EXPECT_THROW(mapped(vec4(0.5f), {{"space", "world"}}), InputError);
  EXPECT_THROW(mapped(vec4(0.5f), {{"scale", "big"}}), InputError);
}

}  // namespace
}  // namespace relief::test

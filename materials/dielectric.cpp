// `dielectric`: glass and other clear dielectrics, smooth or rough, reflecting and
// transmitting. Smooth: two Dirac lobes, mirror reflection and Snell refraction, one picked
// with probability equal to the exact Fresnel reflectance. Rough: the GGX microfacet BSDF of
// Walter et al. 2007 ("Microfacet Models for Refraction through Rough Surfaces"), visible
// normals sampled from the side of wo (Heitz 2018), height-correlated Smith shadowing, the lobe
// again picked by the Fresnel reflectance at the sampled microfacet. The shading normal points
// to the exterior; wo below it means the path is inside the glass (1/ior then), so the frame is
// never flipped. Refracted throughput carries the radiance scaling 1 / eta_rel², reported in
// BsdfSample::eta (why: docs/materials.md).
//
// Parameters: kParams below (`relief plugins --doc dielectric` prints them).
// Scene example: kExample below.
#include <relief/bsdf_math.h>
#include <relief/plugin.h>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"ior", "float", "1.5",
     "interior / exterior index of refraction, > 0 (1 = index-matched: light passes straight "
     "through)"},
    {"roughness", "float or data texture", "0",
     "0 = smooth; else GGX α = roughness² (α < 1e-3 is smooth)"},
    {"transmittance", "colour or texture", "1", "multiplies refracted light, clamped to [0, 1]"},
    {"tint", "colour or texture", "1", "another name for \"transmittance\" (give one of them)"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "glass": {"type": "dielectric", "ior": 1.5},
    "frosted": {"type": "dielectric", "ior": 1.5, "roughness": 0.3,
                "transmittance": [0.9, 0.95, 1.0]}
  }
})";

class SmoothDielectricBsdf final : public LocalBsdf {
 public:
  SmoothDielectricBsdf(const Frame& frame, float eta, const Color& transmittance)
      : LocalBsdf(frame), eta_(eta), transmittance_(transmittance) {}

  uint32_t flags() const override { return kReflection | kTransmission | kSpecular; }
  Color albedo() const override { return transmittance_; }

 protected:
  Color evalLocal(const vec3&, const vec3&) const override { return Color(0); }
  float pdfLocal(const vec3&, const vec3&) const override { return 0.0f; }
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z == 0) return false;
    float cosThetaT;
    const float f = bsdf::fresnelDielectric(wo.z, eta_, &cosThetaT);
    if (u.x < f) {
      out->wi = vec3(-wo.x, -wo.y, wo.z);
      out->pdf = f;
      out->weight = Color(1);
      out->lobe = kReflection | kSpecular;
      out->eta = 1.0f;
      return true;
    }
    // cosThetaT is on the far side of the interface; tangential components scale by
    // n_wo / n_wi (Snell), mirrored through the normal.
    const float etaRel = wo.z > 0 ? eta_ : 1.0f / eta_;
    out->wi = glm::normalize(vec3(-wo.x / etaRel, -wo.y / etaRel, cosThetaT));
    out->pdf = 1.0f - f;
    out->weight = transmittance_ / (etaRel * etaRel);
    out->lobe = kTransmission | kSpecular;
    out->eta = etaRel;
    return true;
  }

 private:
  float eta_;
  Color transmittance_;
};

// Walter et al. 2007 with visible-normal sampling. Per direction pair, the "generalised
// half vector" m = normalize(wo + eta_rel · wi) (turned to the upper hemisphere) is the
// only microfacet normal that scatters wo into wi.
class RoughDielectricBsdf final : public LocalBsdf {
 public:
  RoughDielectricBsdf(const Frame& frame, float eta, float alpha, const Color& transmittance)
      : LocalBsdf(frame), eta_(eta), ggx_(alpha), transmittance_(transmittance) {}

  uint32_t flags() const override { return kReflection | kTransmission | kGlossy; }
  Color albedo() const override { return transmittance_; }

 protected:
  // Everything eval and pdf share for one direction pair.
  struct Configuration {
    bool valid = false;
    bool reflect = false;
    float etaRel = 1;  // n_wi side / n_wo side
    vec3 m{0};
    float fresnel = 0;
  };
  Configuration configure(const vec3& wo, const vec3& wi) const {
    Configuration c;
    if (wo.z == 0 || wi.z == 0) return c;
    c.reflect = wo.z * wi.z > 0;
    c.etaRel = c.reflect ? 1.0f : (wo.z > 0 ? eta_ : 1.0f / eta_);
    vec3 h = wo + wi * c.etaRel;
    if (glm::dot(h, h) <= 1e-12f) return c;
    c.m = glm::normalize(h);
    if (c.m.z < 0) c.m = -c.m;
    // Discard microfacets seen from behind by either direction.
    if (glm::dot(c.m, wo) * wo.z <= 0 || glm::dot(c.m, wi) * wi.z <= 0) return c;
    c.fresnel = bsdf::fresnelDielectric(glm::dot(wo, c.m), eta_);
    c.valid = true;
    return c;
  }

  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    const Configuration c = configure(wo, wi);
    if (!c.valid) return Color(0);
    const float d = ggx_.D(c.m), g = ggx_.G2(wo, wi);
    if (c.reflect) return Color(c.fresnel * d * g / (4.0f * std::abs(wo.z)));
    const float woM = glm::dot(wo, c.m), wiM = glm::dot(wi, c.m);
    const float denom = bsdf::sqr(wiM + woM / c.etaRel);
    if (denom <= 0) return Color(0);
    // |wi·m| |wo·m| / (|cos θo| |cos θi|) · (1 − F) D G / (wi·m + wo·m / eta)², times
    // |cos θi|, and radiance scaling 1 / eta².
    const float ft = (1.0f - c.fresnel) * d * g * std::abs(wiM * woM) /
                     (denom * std::abs(wo.z) * c.etaRel * c.etaRel);
    return transmittance_ * ft;
  }

  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    const Configuration c = configure(wo, wi);
    if (!c.valid) return 0.0f;
    const float visible = ggx_.visiblePdf(wo, c.m);
    const float woM = glm::dot(wo, c.m);
    if (c.reflect) return c.fresnel * visible / (4.0f * std::abs(woM));
    const float wiM = glm::dot(wi, c.m);
    const float denom = bsdf::sqr(wiM + woM / c.etaRel);
    if (denom <= 0) return 0.0f;
    return (1.0f - c.fresnel) * visible * std::abs(wiM) / denom;
  }

  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z == 0) return false;
    const vec3 m = ggx_.sampleVisible(wo, vec2(u.y, u.z));
    const float woM = glm::dot(wo, m);
    if (woM * wo.z <= 0) return false;
    const float f = bsdf::fresnelDielectric(woM, eta_);
    const float g1 = ggx_.G1(wo);
    const float visible = ggx_.visiblePdf(wo, m);
    vec3 wi;
    if (u.x < f) {
      wi = bsdf::reflect(wo, m);
      if (!bsdf::sameHemisphere(wo, wi)) return false;
      out->pdf = f * visible / (4.0f * std::abs(woM));
      out->weight = Color(ggx_.G2(wo, wi) / g1);
      out->lobe = kReflection | kGlossy;
      out->eta = 1.0f;
    } else {
      float etaRel;
      if (!bsdf::refract(wo, m, eta_, &wi, &etaRel)) return false;  // f == 1 there anyway
      if (wi.z == 0 || bsdf::sameHemisphere(wo, wi)) return false;
      const float wiM = glm::dot(wi, m);
      const float denom = bsdf::sqr(wiM + woM / etaRel);
      if (denom <= 0) return false;
      out->pdf = (1.0f - f) * visible * std::abs(wiM) / denom;
      out->weight = transmittance_ * (ggx_.G2(wo, wi) / (g1 * etaRel * etaRel));
      out->lobe = kTransmission | kGlossy;
      out->eta = etaRel;
    }
    out->wi = wi;
    return out->pdf > 0 && std::isfinite(out->pdf);
  }

 private:
  float eta_;
  bsdf::Ggx ggx_;
  Color transmittance_;
};

class DielectricMaterial final : public Material {
 public:
  explicit DielectricMaterial(const Params& params)
      : eta_(params.getFloat("ior", 1.5f)),
        roughness_(params.getDataTexture("roughness", Color(0))) {
    if (!(eta_ > 0)) params.fail("'ior' must be > 0");
    if (params.has("tint") && params.has("transmittance"))
      params.fail("'tint' is an alias of 'transmittance': give one of them");
    transmittance_ = params.has("tint") ? params.getTexture("tint", Color(1))
                                        : params.getTexture("transmittance", Color(1));
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    const Color transmittance =
        glm::clamp(Color(bsdf::lookup(*transmittance_, sp)), Color(0), Color(1));
    const float alpha = bsdf::roughnessToAlpha(bsdf::lookup(*roughness_, sp).x);
    // An index-matched interface does not bend light, whatever the roughness.
    if (alpha < bsdf::Ggx::kSmoothAlpha || eta_ == 1.0f)
      return arena.make<SmoothDielectricBsdf>(sp.frame, eta_, transmittance);
    return arena.make<RoughDielectricBsdf>(sp.frame, eta_, alpha, transmittance);
  }

 private:
  float eta_;
  const Texture* roughness_;
  const Texture* transmittance_ = nullptr;
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::DielectricMaterial,
                         "glass: smooth or rough (GGX, Walter 2007) reflection and refraction",
                         relief::kParamGroups, relief::kExample)

// `conductor`: metal, a smooth mirror or a rough GGX microfacet reflector. Metals absorb what
// they do not reflect, so the whole look is the Fresnel reflectance, given either physically,
// as a complex index of refraction eta + i k per RGB channel (exact conductor Fresnel), or
// artistically, as the normal-incidence colour F0 with Schlick's approximation (what glTF's
// metallic-roughness maps to). Rough: GGX with α = roughness² (Burley/glTF mapping), sampled
// with visible normals (Heitz 2018), height-correlated Smith shadowing; α < 1e-3 is a perfect
// mirror (a Dirac lobe, kSpecular). The presets are RGB fits of measured spectra at roughly
// 650/550/450 nm: fine for a three-channel renderer, not for spectral work. Opaque and
// two-sided: seen from the back of the geometry the surface is mirrored to the viewer's side.
//
// Parameters: kParams below (`relief plugins --doc conductor` prints them).
// Scene example: kExample below.
#include <relief/bsdf_math.h>
#include <relief/plugin.h>

#include <string>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"roughness", "float or data texture", "0",
     "0 = perfect mirror; else GGX α = roughness² (a texture's red channel)"},
    {"material", "string", "\"Au\"", "complex IOR preset: \"Au\" | \"Ag\" | \"Cu\" | \"Al\""},
    {"eta", "[r, g, b]", "the preset's", "complex IOR, real part (> 0), instead of \"material\""},
    {"k", "[r, g, b]", "the preset's", "complex IOR, imaginary part (>= 0), with \"eta\""},
    {"color", "colour or texture", "none",
     "F0 for Schlick's Fresnel (the glTF metallic path); not with eta, k or material"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "gold": {"type": "conductor", "material": "Au", "roughness": 0.3},
    "chrome": {"type": "conductor", "eta": [3.1, 3.1, 2.4], "k": [3.3, 3.3, 3.1]},
    "gltf": {"type": "conductor", "color": {"texture": "base.png"},
             "roughness": {"texture": "rough.png", "channel": 1}}
  }
})";

struct ComplexIor {
  const char* name;
  Color eta, k;
};

constexpr ComplexIor kPresets[] = {
    {"Au", {0.143119f, 0.374957f, 1.442480f}, {3.983160f, 2.385720f, 1.603220f}},
    {"Ag", {0.155265f, 0.116723f, 0.138342f}, {4.828350f, 3.122250f, 2.146960f}},
    {"Cu", {0.200438f, 0.924033f, 1.102210f}, {3.912950f, 2.452850f, 2.142190f}},
    {"Al", {1.657460f, 0.880369f, 0.521229f}, {9.223870f, 6.269520f, 4.837000f}},
};

// Either the exact conductor Fresnel or Schlick's; chosen per material, evaluated per
// microfacet.
struct ConductorFresnel {
  bool schlick = false;
  Color f0{1};         // Schlick
  Color eta{1}, k{0};  // exact

  Color operator()(float cosTheta) const {
    return schlick ? bsdf::fresnelSchlick(cosTheta, f0) : bsdf::fresnelConductor(cosTheta, eta, k);
  }
};

class SmoothConductorBsdf final : public LocalBsdf {
 public:
  SmoothConductorBsdf(const Frame& frame, const ConductorFresnel& fresnel)
      : LocalBsdf(frame), fresnel_(fresnel) {}

  uint32_t flags() const override { return kReflection | kSpecular; }
  Color albedo() const override { return fresnel_(1.0f); }

 protected:
  Color evalLocal(const vec3&, const vec3&) const override { return Color(0); }
  float pdfLocal(const vec3&, const vec3&) const override { return 0.0f; }
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z <= 0) return false;
    out->wi = vec3(-wo.x, -wo.y, wo.z);
    out->weight = fresnel_(wo.z);
    out->pdf = 1.0f;
    out->lobe = kReflection | kSpecular;
    out->eta = 1.0f;
    return true;
  }

 private:
  ConductorFresnel fresnel_;
};

// f(wo, wi) = F(wo·m) D(m) G2(wo, wi) / (4 cos θo cos θi), m the half vector.
class RoughConductorBsdf final : public LocalBsdf {
 public:
  RoughConductorBsdf(const Frame& frame, const ConductorFresnel& fresnel, float alpha)
      : LocalBsdf(frame), fresnel_(fresnel), ggx_(alpha) {}

  uint32_t flags() const override { return kReflection | kGlossy; }
  Color albedo() const override { return fresnel_(1.0f); }

 protected:
  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return Color(0);
    const vec3 h = wo + wi;
    if (glm::dot(h, h) <= 0) return Color(0);
    const vec3 m = glm::normalize(h);
    return fresnel_(glm::dot(wo, m)) * (ggx_.D(m) * ggx_.G2(wo, wi) / (4.0f * wo.z));
  }
  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return 0.0f;
    const vec3 h = wo + wi;
    if (glm::dot(h, h) <= 0) return 0.0f;
    const vec3 m = glm::normalize(h);
    // Jacobian of the reflection map: dωm/dωi = 1 / (4 |wi·m|).
    return ggx_.G1(wo) * ggx_.D(m) / (4.0f * wo.z);
  }
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z <= 0) return false;
    const vec3 m = ggx_.sampleVisible(wo, vec2(u.y, u.z));
    const float woDotM = glm::dot(wo, m);
    if (woDotM <= 0) return false;
    const vec3 wi = bsdf::reflect(wo, m);
    if (wi.z <= 0) return false;  // reflected below the horizon: that energy is lost
    const float g1 = ggx_.G1(wo);
    out->wi = wi;
    out->pdf = g1 * ggx_.D(m) / (4.0f * wo.z);
    // eval / pdf with D and the cosines cancelled.
    out->weight = fresnel_(woDotM) * (ggx_.G2(wo, wi) / g1);
    out->lobe = kReflection | kGlossy;
    out->eta = 1.0f;
    return out->pdf > 0;
  }

 private:
  ConductorFresnel fresnel_;
  bsdf::Ggx ggx_;
};

class ConductorMaterial final : public Material {
 public:
  explicit ConductorMaterial(const Params& params)
      : roughness_(params.getDataTexture("roughness", Color(0))) {
    const bool hasColor = params.has("color");
    const bool hasEta = params.has("eta"), hasK = params.has("k");
    const bool hasPreset = params.has("material");
    if (hasColor) {
      if (hasEta || hasK || hasPreset)
        params.fail("give either 'color' (Schlick) or 'eta'/'k'/'material', not both");
      fresnel_.schlick = true;
      color_ = params.getTexture("color", Color(1));
      return;
    }
    if (hasEta != hasK) params.fail("'eta' and 'k' go together: give both");
    if (hasEta) {
      if (hasPreset) params.fail("give either 'material' or 'eta'/'k', not both");
      fresnel_.eta = params.getColor("eta", Color(1));
      fresnel_.k = params.getColor("k", Color(0));
      for (int c = 0; c < 3; ++c)
        if (!(fresnel_.eta[c] > 0) || fresnel_.k[c] < 0)
          params.fail("'eta' must be > 0 and 'k' >= 0 in every channel");
      return;
    }
    const std::string preset = params.getString("material", "Au");
    for (const ComplexIor& p : kPresets) {
      if (preset == p.name) {
        fresnel_.eta = p.eta;
        fresnel_.k = p.k;
        return;
      }
    }
    params.fail("unknown conductor 'material' \"" + preset + "\" (known: Au, Ag, Cu, Al)");
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    ConductorFresnel fresnel = fresnel_;
    if (fresnel.schlick)
      fresnel.f0 = glm::clamp(Color(bsdf::lookup(*color_, sp)), Color(0), Color(1));
    const Frame frame = bsdf::viewerSideFrame(sp);
    const float alpha = bsdf::roughnessToAlpha(bsdf::lookup(*roughness_, sp).x);
    if (alpha < bsdf::Ggx::kSmoothAlpha) return arena.make<SmoothConductorBsdf>(frame, fresnel);
    return arena.make<RoughConductorBsdf>(frame, fresnel, alpha);
  }

 private:
  const Texture* roughness_;
  const Texture* color_ = nullptr;
  ConductorFresnel fresnel_;
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::ConductorMaterial,
                         "metal: smooth mirror or rough GGX, complex IOR or Schlick colour",
                         relief::kParamGroups, relief::kExample)

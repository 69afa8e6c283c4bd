// `gltf_pbr`: the glTF 2.0 metallic-roughness material (the specification's Appendix B), with
// KHR_materials_ior, KHR_materials_specular's factor and KHR_materials_emissive_strength, every
// parameter per texel. Two lobes share one GGX distribution (α = roughness², height-correlated
// Smith, visible-normal sampling) and are mixed by metallic:
//   metal:      F_m D G2 / (4 cos θo cos θi),  Schlick F_m with f0 = baseColor, f90 = 1;
//   dielectric: F_d D G2 / (4 cos θo cos θi) over a Lambertian base, Schlick F_d with
//               f0 = ((ior − 1) / (ior + 1))² · specular and f90 = specular.
// Mixing two Schlick terms is one Schlick term with f0 = mix(f0_d, baseColor, metallic) and
// f90 = mix(specular, 1, metallic), so the specular part is a single lobe. The base is the
// energy-coupled diffuse lobe (as `plastic`'s): it receives exactly what the dielectric
// specular lobe does not reflect, which the spec's (1 − F(v·h)) weighting only approximates,
// so a white dielectric is white and nothing reflects more than comes in. The model, its table
// and its sampling: docs/materials.md. Emission is added to the surface, toward the viewer on
// either side (the BSDF is two-sided too). Opaque: seen from the back of the geometry the
// surface is mirrored to the viewer's side. COLOR_0 (ShadingPoint::color) multiplies the base
// colour.
//
// Parameters: kParams below (`relief plugins --doc gltf_pbr` prints them).
// Scene example: kExample below.
#include <relief/bsdf_math.h>
#include <relief/plugin.h>

#include <algorithm>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"base_color", "colour or texture", "1",
     "baseColorFactor × baseColorTexture (sRGB), × COLOR_0; clamped to [0, 1]"},
    {"metallic", "float in [0, 1]", "1", "metallicFactor"},
    {"roughness", "float in [0, 1]", "1", "roughnessFactor (perceptual: GGX α = roughness²)"},
    {"metallic_roughness", "data texture", "none",
     "metallicRoughnessTexture: G × roughness, B × metallic"},
    {"emission", "colour", "0",
     "emitted radiance: emissiveFactor × KHR_materials_emissive_strength, >= 0"},
    {"emission_texture", "colour texture", "none", "emissiveTexture (sRGB), × emission"},
    {"ior", "float", "1.5", "KHR_materials_ior: the dielectric's index of refraction, >= 1"},
    {"specular", "float in [0, 1]", "1",
     "KHR_materials_specular's specularFactor: scales the dielectric's reflection"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "helmet": {"type": "gltf_pbr", "base_color": {"texture": "albedo.png"},
               "metallic_roughness": {"texture": "orm.png"},
               "emission": 1, "emission_texture": {"texture": "emissive.png"}},
    "red_paint": {"type": "gltf_pbr", "base_color": [0.8, 0.1, 0.1], "metallic": 0,
                  "roughness": 0.4}
  }
})";

// Schlick's (1 − cos)⁵.
float fifthPower(float x) {
  const float x2 = x * x;
  return x2 * x2 * x;
}

// Directional albedo of the GGX lobe with Schlick's Fresnel, split as glTF renderers' "split
// sum" does: ∫ F D G2 / (4 cos θo) dωi = f0 · A(μ, r) + (f90 − f0) · B(μ, r), where A is the
// lobe's albedo with F = 1 and B its (1 − wo·m)⁵ moment. Linear in f0 and f90, so one table
// serves every material. Rows are roughness r = j / (kRoughness − 1) (row 0 is the smooth
// mirror: A = 1, B = (1 − μ)⁵); columns sit at μ = (i / (kMu − 1))², dense near grazing.
// Lookups are bilinear and the averages integrate that very interpolant, which keeps the
// coupled diffuse lobe's energy balance exact up to quadrature error.
class SchlickAlbedoTable {
 public:
  static constexpr int kMu = 32;
  static constexpr int kRoughness = 32;
  static constexpr int kStrata = 24;  // kStrata² VNDF samples per entry

  struct Moments {
    float a = 0, b = 0;
    float albedo(float f0, float f90) const { return f0 * a + (f90 - f0) * b; }
    Color albedo(const Color& f0, const Color& f90) const { return f0 * a + (f90 - f0) * b; }
  };

  SchlickAlbedoTable() {
    for (int j = 0; j < kRoughness; ++j) {
      const float alpha = bsdf::roughnessToAlpha(float(j) / (kRoughness - 1));
      for (int i = 0; i < kMu; ++i) {
        const float mu = std::max(muAt(i), 1e-4f);
        table_[j][i] = j == 0 ? Moments{1, fifthPower(1 - mu)} : integrate(mu, alpha);
      }
    }
    for (int j = 0; j < kRoughness; ++j) {
      constexpr int kSteps = 1024;
      double a = 0, b = 0;
      for (int s = 0; s < kSteps; ++s) {
        const float mu = (s + 0.5f) / kSteps;
        const Moments m = rowLookup(j, mu);
        a += m.a * mu;
        b += m.b * mu;
      }
      average_[j] = {float(2 * a / kSteps), float(2 * b / kSteps)};
    }
  }

  Moments at(float mu, float roughness) const {
    float w;
    const int j = rowOf(roughness, &w);
    return blend(rowLookup(j, mu), rowLookup(j + 1, mu), w);
  }
  // The cosine-weighted averages 2 ∫ A μ dμ and 2 ∫ B μ dμ.
  Moments average(float roughness) const {
    float w;
    const int j = rowOf(roughness, &w);
    return blend(average_[j], average_[j + 1], w);
  }

 private:
  static float muAt(int i) { return bsdf::sqr(float(i) / (kMu - 1)); }
  static Moments blend(const Moments& p, const Moments& q, float w) {
    return {(1 - w) * p.a + w * q.a, (1 - w) * p.b + w * q.b};
  }

  // Stratified visible-normal sampling, whose estimators G2 / G1 and (1 − wo·m)⁵ G2 / G1 are
  // bounded and smooth: a few hundred samples give ~1e-3 accuracy.
  static Moments integrate(float mu, float alpha) {
    const bsdf::Ggx ggx(alpha);
    const vec3 wo(bsdf::safeSqrt(1 - mu * mu), 0, mu);
    const float g1 = ggx.G1(wo);
    double a = 0, b = 0;
    for (int s = 0; s < kStrata; ++s) {
      for (int t = 0; t < kStrata; ++t) {
        const vec2 u((s + 0.5f) / kStrata, (t + 0.5f) / kStrata);
        const vec3 m = ggx.sampleVisible(wo, u);
        const vec3 wi = bsdf::reflect(wo, m);
        if (wi.z <= 0) continue;
        const float weight = ggx.G2(wo, wi) / g1;
        a += weight;
        b += weight * fifthPower(1 - std::clamp(glm::dot(wo, m), 0.0f, 1.0f));
      }
    }
    const double n = kStrata * kStrata;
    return {float(a / n), float(b / n)};
  }

  static int rowOf(float roughness, float* w) {
    const float x = std::clamp(roughness, 0.0f, 1.0f) * (kRoughness - 1);
    const int j = std::min(int(x), kRoughness - 2);
    *w = x - j;
    return j;
  }
  Moments rowLookup(int j, float mu) const {
    const float x = std::sqrt(std::clamp(mu, 0.0f, 1.0f)) * (kMu - 1);
    const int i = std::min(int(x), kMu - 2);
    return blend(table_[j][i], table_[j][i + 1], x - i);
  }

  Moments table_[kRoughness][kMu];
  Moments average_[kRoughness];
};

// Built on first use (a few milliseconds), shared by every gltf_pbr material.
const SchlickAlbedoTable& schlickAlbedoTable() {
  static const SchlickAlbedoTable table;
  return table;
}

// Everything the BSDF needs, fixed per shading point.
struct GltfLobes {
  Color baseColor{1};
  float metallic = 1;
  float roughness = 1;
  bool smooth = false;  // α < kSmoothAlpha: the specular lobe is a Dirac mirror
  bsdf::Ggx ggx{1.0f};
  float dielectricF0 = 0.04f, dielectricF90 = 1;
  Color f0{1}, f90{1};         // the mixed specular lobe's Schlick terms
  float diffuseNorm = kInvPi;  // (1 − metallic) / (π (1 − E_d,avg))
  const SchlickAlbedoTable* table = nullptr;

  Color fresnel(float cosTheta) const {
    return f0 + (f90 - f0) * fifthPower(std::clamp(1.0f - std::abs(cosTheta), 0.0f, 1.0f));
  }
  // Directional albedo of the dielectric's specular lobe alone (what its base does not get):
  // Schlick's F itself when smooth, else the table's.
  float dielectricAlbedo(float mu) const {
    if (smooth) return dielectricF0 + (dielectricF90 - dielectricF0) * fifthPower(1 - mu);
    return table->at(mu, roughness).albedo(dielectricF0, dielectricF90);
  }
  // Its cosine-weighted average; smooth: 2 ∫ (1 − μ)⁵ μ dμ = 1/21.
  float dielectricAverage() const {
    if (smooth) return dielectricF0 + (dielectricF90 - dielectricF0) / 21.0f;
    return table->average(roughness).albedo(dielectricF0, dielectricF90);
  }
  Color specularAlbedo(float mu) const {
    return smooth ? fresnel(mu) : table->at(mu, roughness).albedo(f0, f90);
  }
};

class GltfPbrBsdf final : public LocalBsdf {
 public:
  GltfPbrBsdf(const Frame& frame, const GltfLobes& lobes) : LocalBsdf(frame), lobes_(lobes) {}

  uint32_t flags() const override {
    return kReflection | (lobes_.metallic < 1 ? kDiffuse : 0u) |
           (lobes_.smooth ? kSpecular : kGlossy);
  }
  Color albedo() const override { return lobes_.baseColor; }

 protected:
  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return Color(0);
    Color f = evalDiffuse(wo, wi);
    if (!lobes_.smooth) f += evalSpecular(wo, wi);
    return f;
  }

  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return 0.0f;
    const float pSpecular = specularProbability(wo);
    float pdf = (1 - pSpecular) * bsdf::cosineHemispherePdf(wi);
    if (!lobes_.smooth) pdf += pSpecular * pdfSpecular(wo, wi);
    return pdf;
  }

  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z <= 0) return false;
    const float pSpecular = specularProbability(wo);
    const bool pickSpecular = u.x < pSpecular;
    out->eta = 1.0f;
    if (lobes_.smooth && pickSpecular) {
      out->wi = vec3(-wo.x, -wo.y, wo.z);
      out->pdf = pSpecular;
      out->weight = lobes_.fresnel(wo.z) / pSpecular;
      out->lobe = kReflection | kSpecular;
      return true;
    }
    const vec3 wi = pickSpecular ? bsdf::reflect(wo, lobes_.ggx.sampleVisible(wo, vec2(u.y, u.z)))
                                 : bsdf::squareToCosineHemisphere(vec2(u.y, u.z));
    if (wi.z <= 0) return false;
    const float pdf = pdfLocal(wo, wi);
    if (!(pdf > 0)) return false;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = evalLocal(wo, wi) / pdf;
    out->lobe = kReflection | (pickSpecular ? kGlossy : kDiffuse);
    return true;
  }

 private:
  Color evalDiffuse(const vec3& wo, const vec3& wi) const {
    if (lobes_.metallic >= 1) return Color(0);
    const float transfer =
        (1 - lobes_.dielectricAlbedo(wo.z)) * (1 - lobes_.dielectricAlbedo(wi.z));
    return lobes_.baseColor * (lobes_.diffuseNorm * transfer * wi.z);
  }
  Color evalSpecular(const vec3& wo, const vec3& wi) const {
    const vec3 h = wo + wi;
    if (glm::dot(h, h) <= 0) return Color(0);
    const vec3 m = glm::normalize(h);
    return lobes_.fresnel(glm::dot(wo, m)) *
           (lobes_.ggx.D(m) * lobes_.ggx.G2(wo, wi) / (4.0f * wo.z));
  }
  float pdfSpecular(const vec3& wo, const vec3& wi) const {
    const vec3 h = wo + wi;
    if (glm::dot(h, h) <= 0) return 0.0f;
    const vec3 m = glm::normalize(h);
    return lobes_.ggx.G1(wo) * lobes_.ggx.D(m) / (4.0f * wo.z);
  }
  // The lobes' shares of the directional albedo at wo.
  float specularProbability(const vec3& wo) const {
    const float specular = bsdf::luminance(lobes_.specularAlbedo(wo.z));
    const float diffuse = (1 - lobes_.metallic) * bsdf::luminance(lobes_.baseColor) *
                          (1 - lobes_.dielectricAlbedo(wo.z));
    const float total = specular + diffuse;
    return total > 0 ? specular / total : 0.5f;
  }

  GltfLobes lobes_;
};

class GltfPbrMaterial final : public Material {
 public:
  explicit GltfPbrMaterial(const Params& params)
      : baseColor_(params.getTexture("base_color", Color(1))),
        metallic_(params.getFloat("metallic", 1.0f)),
        roughness_(params.getFloat("roughness", 1.0f)),
        metallicRoughness_(params.getDataTexture("metallic_roughness", Color(1))),
        emission_(params.getColor("emission", Color(0))),
        emissionTexture_(params.getTexture("emission_texture", Color(1))),
        ior_(params.getFloat("ior", 1.5f)),
        specular_(params.getFloat("specular", 1.0f)) {
    if (!(metallic_ >= 0 && metallic_ <= 1)) params.fail("'metallic' must lie in [0, 1]");
    if (!(roughness_ >= 0 && roughness_ <= 1)) params.fail("'roughness' must lie in [0, 1]");
    if (!(ior_ >= 1)) params.fail("'ior' must be >= 1");
    if (!(specular_ >= 0 && specular_ <= 1)) params.fail("'specular' must lie in [0, 1]");
    if (!(emission_.x >= 0 && emission_.y >= 0 && emission_.z >= 0))
      params.fail("'emission' must be >= 0 in every channel");
    dielectricF0_ = bsdf::sqr((ior_ - 1) / (ior_ + 1)) * specular_;
    averageEmission_ = emission_ * textureMean(*emissionTexture_);
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    const vec4 mr = bsdf::lookup(*metallicRoughness_, sp);  // glTF: G roughness, B metallic
    const Color vertexColor(sp.color);
    GltfLobes lobes;
    lobes.table = &schlickAlbedoTable();
    lobes.baseColor =
        glm::clamp(Color(bsdf::lookup(*baseColor_, sp)) * vertexColor, Color(0), Color(1));
    lobes.metallic = std::clamp(metallic_ * mr.z, 0.0f, 1.0f);
    lobes.roughness = std::clamp(roughness_ * mr.y, 0.0f, 1.0f);
    const float alpha = bsdf::roughnessToAlpha(lobes.roughness);
    lobes.smooth = alpha < bsdf::Ggx::kSmoothAlpha;
    if (!lobes.smooth) lobes.ggx = bsdf::Ggx(alpha);
    lobes.dielectricF0 = dielectricF0_;
    lobes.dielectricF90 = specular_;
    lobes.f0 = glm::mix(Color(dielectricF0_), lobes.baseColor, lobes.metallic);
    lobes.f90 = glm::mix(Color(specular_), Color(1), lobes.metallic);
    lobes.diffuseNorm =
        (1 - lobes.metallic) * kInvPi / std::max(1 - lobes.dielectricAverage(), 1e-4f);
    return arena.make<GltfPbrBsdf>(bsdf::viewerSideFrame(sp), lobes);
  }

  Color emission(const ShadingPoint& sp) const override {
    if (!isEmissive()) return Color(0);
    return emission_ * Color(bsdf::lookup(*emissionTexture_, sp));
  }
  bool isEmissive() const override { return std::max({emission_.x, emission_.y, emission_.z}) > 0; }
  Color averageEmission() const override { return averageEmission_; }

 private:
  // The texture's mean over the unit square, from a grid of lookups each filtered over its
  // cell: the emitter's power for light selection (it need not be exact).
  static Color textureMean(const Texture& texture) {
    if (texture.isConstant()) return Color(texture.eval(vec2(0), vec2(0), vec2(0)));
    constexpr int kCells = 32;
    const vec2 du(1.0f / kCells, 0), dv(0, 1.0f / kCells);
    Color sum(0);
    for (int j = 0; j < kCells; ++j)
      for (int i = 0; i < kCells; ++i)
        sum += Color(texture.eval(vec2((i + 0.5f) / kCells, (j + 0.5f) / kCells), du, dv));
    return sum / float(kCells * kCells);
  }

  const Texture* baseColor_;
  float metallic_, roughness_;
  const Texture* metallicRoughness_;
  Color emission_;
  const Texture* emissionTexture_;
  float ior_, specular_;
  float dielectricF0_ = 0.04f;
  Color averageEmission_{0};
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::GltfPbrMaterial,
                         "glTF 2.0 metallic-roughness: GGX metal and dielectric over diffuse",
                         relief::kParamGroups, relief::kExample)

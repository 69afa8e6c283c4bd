// `plastic`: coated diffuse, a Lambertian base under a clear dielectric coat, smooth or rough:
// paint, plastic, varnished wood, ceramic. The coat reflects like a dielectric interface (a
// Dirac mirror lobe weighted by the exact Fresnel reflectance when smooth, the GGX microfacet
// lobe with visible-normal sampling when rough); the base is the energy-coupled diffuse lobe of
// Kelemen & Szirmay-Kalos 2001, which receives exactly what the coat does not reflect, so the
// BSDF is reciprocal and never reflects more than comes in (a white plastic is exactly white).
// The model, its coat albedo table and its sampling: docs/materials.md. Opaque and two-sided:
// seen from the back of the geometry the surface is mirrored to the viewer's side.
//
// Parameters: kParams below (`relief plugins --doc plastic` prints them).
// Scene example: kExample below.
#include <relief/bsdf_math.h>
#include <relief/plugin.h>

#include <map>
#include <memory>
#include <mutex>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"color", "colour or texture", "0.5", "diffuse albedo of the base, clamped to [0, 1]"},
    {"roughness", "float or data texture", "0",
     "0 = smooth coat (Dirac); else GGX α = roughness² (α < 1e-3 is smooth)"},
    {"ior", "float", "1.5", "the coat's index of refraction, > 0"},
    {"specular", "float in [0, 1]", "1",
     "scales the coat's reflection; the base gets what is left"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "red_plastic": {"type": "plastic", "color": [0.7, 0.1, 0.1], "roughness": 0.2},
    "glazed_tile": {"type": "plastic", "color": {"texture": "tile.png"}, "ior": 1.6}
  }
})";

// Directional albedo E(μ, roughness) of a rough dielectric reflection lobe for one ior, so
// that the diffuse base can receive exactly what the coat does not reflect. Rows are
// roughness r = j / (kRoughness − 1) (row 0 is the smooth Fresnel curve); columns sit at
// μ = (i / (kMu − 1))², dense near grazing where F changes fastest. Lookups are bilinear
// and average() integrates that very interpolant, which keeps the energy balance of the
// coupled diffuse lobe exact up to quadrature error.
class CoatAlbedoTable {
 public:
  static constexpr int kMu = 32;
  static constexpr int kRoughness = 32;
  static constexpr int kStrata = 24;  // kStrata² VNDF samples per entry

  explicit CoatAlbedoTable(float eta) {
    for (int j = 0; j < kRoughness; ++j) {
      const float alpha = bsdf::roughnessToAlpha(float(j) / (kRoughness - 1));
      for (int i = 0; i < kMu; ++i) {
        const float mu = std::max(muAt(i), 1e-4f);
        albedo_[j][i] = j == 0 ? bsdf::fresnelDielectric(mu, eta) : integrate(mu, alpha, eta);
      }
    }
    for (int j = 0; j < kRoughness; ++j) {
      constexpr int kSteps = 1024;
      double sum = 0;
      for (int s = 0; s < kSteps; ++s) {
        const float mu = (s + 0.5f) / kSteps;
        sum += rowLookup(j, mu) * mu;
      }
      average_[j] = float(2.0 * sum / kSteps);
    }
  }

  float albedo(float mu, float roughness) const {
    float w;
    const int j = rowOf(roughness, &w);
    return (1 - w) * rowLookup(j, mu) + w * rowLookup(j + 1, mu);
  }
  float average(float roughness) const {
    float w;
    const int j = rowOf(roughness, &w);
    return (1 - w) * average_[j] + w * average_[j + 1];
  }

 private:
  static float muAt(int i) { return bsdf::sqr(float(i) / (kMu - 1)); }

  // ∫ F D G2 / (4 cos θo) dωi by stratified visible-normal sampling, whose estimator is
  // F(wo·m) G2 / G1: bounded and smooth, so a few hundred samples give ~1e-3 accuracy.
  static float integrate(float mu, float alpha, float eta) {
    const bsdf::Ggx ggx(alpha);
    const vec3 wo(bsdf::safeSqrt(1 - mu * mu), 0, mu);
    const float g1 = ggx.G1(wo);
    double sum = 0;
    for (int a = 0; a < kStrata; ++a) {
      for (int b = 0; b < kStrata; ++b) {
        const vec2 u((a + 0.5f) / kStrata, (b + 0.5f) / kStrata);
        const vec3 m = ggx.sampleVisible(wo, u);
        const vec3 wi = bsdf::reflect(wo, m);
        if (wi.z <= 0) continue;
        sum += bsdf::fresnelDielectric(glm::dot(wo, m), eta) * ggx.G2(wo, wi) / g1;
      }
    }
    return float(sum / (kStrata * kStrata));
  }

  static int rowOf(float roughness, float* w) {
    const float x = std::clamp(roughness, 0.0f, 1.0f) * (kRoughness - 1);
    const int j = std::min(int(x), kRoughness - 2);
    *w = x - j;
    return j;
  }
  float rowLookup(int j, float mu) const {
    const float x = std::sqrt(std::clamp(mu, 0.0f, 1.0f)) * (kMu - 1);
    const int i = std::min(int(x), kMu - 2);
    const float w = x - i;
    return (1 - w) * albedo_[j][i] + w * albedo_[j][i + 1];
  }

  float albedo_[kRoughness][kMu];
  float average_[kRoughness];
};

// One table per distinct ior, shared by every plastic material using it.
std::shared_ptr<const CoatAlbedoTable> coatAlbedoTable(float eta) {
  static std::mutex mutex;
  static std::map<float, std::weak_ptr<const CoatAlbedoTable>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto table = cache[eta].lock()) return table;
  auto table = std::make_shared<const CoatAlbedoTable>(eta);
  cache[eta] = table;
  return table;
}

// What a plastic BSDF needs about its coat, fixed per shading point.
struct Coat {
  float eta = 1.5f;
  float specular = 1;  // multiplies the coat reflection
  float roughness = 0;
  bool smooth = true;
  bsdf::Ggx ggx{1.0f};
  const CoatAlbedoTable* table = nullptr;  // rough coats only
  float averageAlbedo = 0;                 // specular · E_avg

  float albedo(float mu) const {
    return specular * (smooth ? bsdf::fresnelDielectric(mu, eta) : table->albedo(mu, roughness));
  }
};

class PlasticBsdf final : public LocalBsdf {
 public:
  PlasticBsdf(const Frame& frame, const Color& diffuse, const Coat& coat)
      : LocalBsdf(frame),
        diffuse_(diffuse),
        coat_(coat),
        diffuseNorm_(kInvPi / std::max(1.0f - coat.averageAlbedo, 1e-4f)) {}

  uint32_t flags() const override {
    return kReflection | kDiffuse | (coat_.smooth ? kSpecular : kGlossy);
  }
  Color albedo() const override { return diffuse_; }

 protected:
  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return Color(0);
    Color f = evalDiffuse(wo, wi);
    if (!coat_.smooth) f += Color(evalCoat(wo, wi));
    return f;
  }

  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return 0.0f;
    const float pCoat = coatProbability(wo);
    float pdf = (1 - pCoat) * bsdf::cosineHemispherePdf(wi);
    if (!coat_.smooth) pdf += pCoat * pdfCoat(wo, wi);
    return pdf;
  }

  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z <= 0) return false;
    const float pCoat = coatProbability(wo);
    const bool pickCoat = u.x < pCoat;
    if (coat_.smooth && pickCoat) {
      out->wi = vec3(-wo.x, -wo.y, wo.z);
      out->pdf = pCoat;
      out->weight = Color(coat_.specular * bsdf::fresnelDielectric(wo.z, coat_.eta) / pCoat);
      out->lobe = kReflection | kSpecular;
      out->eta = 1.0f;
      return true;
    }
    vec3 wi;
    if (pickCoat) {
      const vec3 m = coat_.ggx.sampleVisible(wo, vec2(u.y, u.z));
      wi = bsdf::reflect(wo, m);
    } else {
      wi = bsdf::squareToCosineHemisphere(vec2(u.y, u.z));
    }
    if (wi.z <= 0) return false;
    const float pdf = pdfLocal(wo, wi);
    if (!(pdf > 0)) return false;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = evalLocal(wo, wi) / pdf;
    out->lobe = kReflection | (pickCoat ? kGlossy : kDiffuse);
    out->eta = 1.0f;
    return true;
  }

 private:
  Color evalDiffuse(const vec3& wo, const vec3& wi) const {
    const float transfer = (1 - coat_.albedo(wo.z)) * (1 - coat_.albedo(wi.z));
    return diffuse_ * (diffuseNorm_ * transfer * wi.z);
  }
  float evalCoat(const vec3& wo, const vec3& wi) const {
    const vec3 m = glm::normalize(wo + wi);
    const float f = bsdf::fresnelDielectric(glm::dot(wo, m), coat_.eta);
    return coat_.specular * f * coat_.ggx.D(m) * coat_.ggx.G2(wo, wi) / (4.0f * wo.z);
  }
  float pdfCoat(const vec3& wo, const vec3& wi) const {
    const vec3 m = glm::normalize(wo + wi);
    return coat_.ggx.G1(wo) * coat_.ggx.D(m) / (4.0f * wo.z);
  }
  float coatProbability(const vec3& wo) const {
    const float e = coat_.albedo(wo.z);
    const float total = e + bsdf::luminance(diffuse_) * (1 - e);
    return total > 0 ? e / total : 0.0f;
  }

  Color diffuse_;
  Coat coat_;
  float diffuseNorm_;  // 1 / (π (1 − E_avg))
};

class PlasticMaterial final : public Material {
 public:
  explicit PlasticMaterial(const Params& params)
      : color_(params.getTexture("color", Color(0.5f))),
        roughness_(params.getDataTexture("roughness", Color(0))),
        eta_(params.getFloat("ior", 1.5f)),
        specular_(params.getFloat("specular", 1.0f)) {
    if (!(eta_ > 0)) params.fail("'ior' must be > 0");
    if (!(specular_ >= 0 && specular_ <= 1)) params.fail("'specular' must lie in [0, 1]");
    smoothAverage_ = bsdf::fresnelDielectricAverage(eta_);
    // A constant smooth coat never needs the (few-millisecond) albedo table.
    if (!roughness_->isConstant() ||
        bsdf::roughnessToAlpha(roughness_->eval(vec2(0), vec2(0), vec2(0)).x) >=
            bsdf::Ggx::kSmoothAlpha)
      table_ = coatAlbedoTable(eta_);
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    const Color diffuse = glm::clamp(Color(bsdf::lookup(*color_, sp)), Color(0), Color(1));
    Coat coat;
    coat.eta = eta_;
    coat.specular = specular_;
    coat.roughness = std::clamp(bsdf::lookup(*roughness_, sp).x, 0.0f, 1.0f);
    const float alpha = bsdf::roughnessToAlpha(coat.roughness);
    coat.smooth = alpha < bsdf::Ggx::kSmoothAlpha || !table_;
    if (coat.smooth) {
      coat.averageAlbedo = specular_ * smoothAverage_;
    } else {
      coat.ggx = bsdf::Ggx(alpha);
      coat.table = table_.get();
      coat.averageAlbedo = specular_ * table_->average(coat.roughness);
    }
    return arena.make<PlasticBsdf>(bsdf::viewerSideFrame(sp), diffuse, coat);
  }

 private:
  const Texture* color_;
  const Texture* roughness_;
  float eta_, specular_;
  float smoothAverage_ = 0;
  std::shared_ptr<const CoatAlbedoTable> table_;
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::PlasticMaterial,
                         "diffuse base under a smooth or rough dielectric coat",
                         relief::kParamGroups, relief::kExample)

// `diffuse`: a Lambertian reflector, the simplest opaque material and the usual base under the
// relief wrappers (`bump`, `normalmap`, ...). It scatters light equally in all directions above
// the surface, f = color / π, and samples the cosine-weighted hemisphere so that the sample
// weight is exactly `color`. Two-sided: seen from the back of the geometry the surface is
// mirrored to the viewer's side; in the BSDF's local frame directions below the shading
// hemisphere (wo.z <= 0 or wi.z <= 0) give zero and sampling fails, as in Mitsuba.
//
// Parameters: kParams below (`relief plugins --doc diffuse` prints them).
// Scene example: kExample below.
#include <relief/bsdf_math.h>
#include <relief/plugin.h>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"color", "colour or texture", "0.5", "diffuse albedo, linear RGB, clamped to [0, 1]"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "wall": {"type": "diffuse", "color": [0.8, 0.8, 0.75]},
    "brick": {"type": "diffuse", "color": {"texture": "brick_albedo.png"}}
  }
})";

class DiffuseBsdf final : public LocalBsdf {
 public:
  DiffuseBsdf(const Frame& frame, const Color& albedo) : LocalBsdf(frame), albedo_(albedo) {}

  uint32_t flags() const override { return kReflection | kDiffuse; }
  Color albedo() const override { return albedo_; }

 protected:
  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return Color(0);
    return albedo_ * (kInvPi * wi.z);
  }
  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    if (wo.z <= 0 || wi.z <= 0) return 0.0f;
    return bsdf::cosineHemispherePdf(wi);
  }
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (wo.z <= 0) return false;
    const vec3 wi = bsdf::squareToCosineHemisphere(vec2(u.y, u.z));
    const float pdf = bsdf::cosineHemispherePdf(wi);
    if (!(pdf > 0)) return false;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = albedo_;
    out->lobe = kReflection | kDiffuse;
    out->eta = 1.0f;
    return true;
  }

 private:
  Color albedo_;
};

class DiffuseMaterial final : public Material {
 public:
  explicit DiffuseMaterial(const Params& params)
      : color_(params.getTexture("color", Color(0.5f))) {}

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    const Color albedo = glm::clamp(Color(bsdf::lookup(*color_, sp)), Color(0), Color(1));
    return arena.make<DiffuseBsdf>(bsdf::viewerSideFrame(sp), albedo);
  }

 private:
  const Texture* color_;
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::DiffuseMaterial, "Lambertian diffuse reflector",
                         relief::kParamGroups, relief::kExample)

// `pom`: steep parallax / parallax occlusion mapping (Kaneko 2001 → McGuire & McGuire 2005,
// Tatarchuk 2006) as a wrapper material, on the same height field and scale as the other methods
// ("Steep Parallax Mapped" in the comparison of the CS300 course slides "Bump Mapping & Normal
// Mapping"). The view ray, continued below the hit, is marched through the relief's shell (the
// height field's range, HeightField::range) in the tangent frame and refined by the secant where
// it meets the height; the wrapped material is shaded there with the bump normal, so its textures
// move with the relief, and with "self_shadow" the shell is marched toward every direction the
// BSDF is asked about, so the relief shadows itself. Silhouettes stay the base surface's and the
// relief casts no shadow on other objects; head-on, or on a field with no range, it is bump
// mapping. The march, its limits and its measurements: docs/parallax-mapping.md.
//
// Parameters: kParamGroups below — its own, the height's slopes (heightshading::kSlopeParams)
// and the fixes (normalfix::kFixParams); `relief plugins --doc pom` prints them.
// Scene example: kExample below; with `--relief pom` the renderer builds the same from a
// relief, options in its "pom" object.
#include <relief/height_shading.h>
#include <relief/plugin.h>

#include <algorithm>
#include <cmath>

#include "shared/normal_fixes.h"
#include "shared/wrapping_material.h"

namespace {

constexpr relief::ParamDoc kParams[] = {
    {"height", "height field", "required",
     "h(u, v) in scene units, as for `bump`; its range bounds the shell"},
    {"material", "material", "required", "the material shaded where the view ray meets the height"},
    {"min_steps", "int", "8", "fewest march steps (1 <= min_steps <= max_steps)"},
    {"max_steps", "int", "64", "most march steps (<= 4096)"},
    {"self_shadow", "bool", "true",
     "march toward each light and BSDF direction: the relief shadows itself"},
};
constexpr relief::ParamGroup kParamGroups[] = {relief::paramGroup("", kParams),
                                               relief::heightshading::kSlopeGroup,
                                               relief::normalfix::kFixGroup};

constexpr char kExample[] = R"({
  "materials": {
    "clay": {"type": "diffuse", "color": 0.8},
    "tiles": {"type": "pom", "material": "clay", "max_steps": 128,
              "height": {"type": "image", "file": "textures/tiles.png", "scale": 0.02}}
  }
})";

using namespace relief;

// The height field's shell around one hit: where a direction runs in UV per unit of height.
struct Shell {
  const HeightField* height;
  vec2 duvdx, duvdy;  // the marches' footprint (marchFootprint)
  float lo, hi;       // bounds of at()
  float offset;       // the height the geometry carries already (0 but on a displaced mesh)
  float pixelSize;    // ½(|du/dx| + |du/dy|): the pixel's footprint in UV, for the step count

  float at(const vec2& uv) const { return height->eval(uv, duvdx, duvdy) - offset; }
};

// The footprint of the march's lookups: round, with the pixel footprint's area (radius
// sqrt|det J|). At grazing views the pixel's footprint is long along the view direction,
// which is the march's own direction in UV: the march samples that length step by step, so
// filtering every step over all of it costs up to 15 anisotropic probes per step for little
// (what it saves and costs: docs/parallax-mapping.md). The shading lookup at the found point
// keeps the full footprint.
void marchFootprint(vec2* duvdx, vec2* duvdy) {
  const float radius = std::sqrt(std::fabs(duvdx->x * duvdy->y - duvdx->y * duvdy->x));
  if (!std::isfinite(radius)) return;
  *duvdx = vec2(radius, 0.0f);
  *duvdy = vec2(0.0f, radius);
}

// Multiplies the wrapped BSDF by the visibility of wi over the height field from the hit.
class SelfShadowBsdf final : public Bsdf {
 public:
  SelfShadowBsdf(const Bsdf* inner, const Shell& shell, const ShadingPoint& sp, vec2 uv, float z,
                 int steps)
      : inner_(inner), shell_(shell), sp_(sp), uv_(uv), z_(z), steps_(steps) {}

  Color eval(const vec3& wo, const vec3& wi) const override {
    const Color f = inner_->eval(wo, wi);
    return f == Color(0.0f) ? f : f * visibility(wi);
  }
  float pdf(const vec3& wo, const vec3& wi) const override { return inner_->pdf(wo, wi); }
  bool sample(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (!inner_->sample(wo, u, out)) return false;
    out->weight *= visibility(out->wi);
    return true;
  }
  uint32_t flags() const override { return inner_->flags(); }
  Color albedo() const override { return inner_->albedo(); }
  vec3 shadingNormal() const override { return inner_->shadingNormal(); }

 private:
  float visibility(const vec3& wi) const {
    const float cosLight = glm::dot(wi, sp_.n);
    if (!(cosLight > 0.0f)) return 1.0f;  // below the base surface: not the shell's business
    vec2 perHeight;
    if (!heightshading::uvOffset(sp_, (wi - sp_.n * cosLight) / cosLight, &perHeight)) return 1.0f;
    // Upward from just above the found point to the top of the shell.
    const float span = shell_.hi - z_;
    if (!(span > 0.0f)) return 1.0f;
    const float bias = 1e-3f * (shell_.hi - shell_.lo);
    for (int i = 1; i <= steps_; ++i) {
      const float z = z_ + bias + span * float(i) / float(steps_);
      if (z >= shell_.hi) break;
      if (shell_.at(uv_ - perHeight * (z_ - z)) > z) return 0.0f;
    }
    return 1.0f;
  }

  const Bsdf* inner_;
  Shell shell_;
  ShadingPoint sp_;
  vec2 uv_;
  float z_;
  int steps_;
};

class PomMaterial final : public WrappingMaterial {
 public:
  explicit PomMaterial(const Params& params) {
    height_ = params.getHeight("height");
    if (!height_) params.fail("'" RELIEF_PLUGIN_NAME "' needs a \"height\" field");
    readWrapped(params, RELIEF_PLUGIN_NAME, "shades");
    minSteps_ = params.getInt("min_steps", 8);
    maxSteps_ = params.getInt("max_steps", 64);
    if (minSteps_ < 1 || maxSteps_ < minSteps_ || maxSteps_ > 4096)
      params.fail("'min_steps' and 'max_steps' must satisfy 1 <= min_steps <= max_steps <= 4096");
    selfShadow_ = params.getBool("self_shadow", true);
    settings_ = heightshading::BumpSettings::fromParams(params);
    fixes_ = normalfix::Options::fromParams(params);
    hasRange_ =
        height_->range(&lo_, &hi_) && std::isfinite(lo_) && std::isfinite(hi_) && lo_ <= hi_;
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    if (!sp.hasUV) return nested_->bsdf(sp, arena);
    Shell shell{height_, vec2(0.0f), vec2(0.0f), lo_, hi_, 0.0f, 0.0f};
    heightshading::footprint(sp, &shell.duvdx, &shell.duvdy);
    shell.pixelSize = 0.5f * (glm::length(shell.duvdx) + glm::length(shell.duvdy));
    marchFootprint(&shell.duvdx, &shell.duvdy);
    if (sp.hasGeometryHeight && std::isfinite(sp.geometryHeight)) {
      // The geometry carries part of it: march through the rest.
      shell.offset = sp.geometryHeight;
      shell.lo -= shell.offset;
      shell.hi -= shell.offset;
    }
    ShadingPoint found = sp;
    float z = 0.0f;
    int steps = 0;
    const bool marched = hasRange_ && march(sp, shell, &found.uv, &z, &steps);
    vec3 normal, tangent;
    if (heightshading::bumpNormal(*height_, found, settings_, &normal, &tangent) !=
        heightshading::BumpResult::kBumped)
      return nested_->bsdf(sp, arena);
    const Bsdf* bsdf = normalfix::shadePerturbed(*nested_, found, normal, tangent, fixes_, arena);
    if (!selfShadow_ || !marched || !bsdf) return bsdf;
    return arena.make<SelfShadowBsdf>(bsdf, shell, found, found.uv, z, std::max(steps / 2, 4));
  }

 private:
  // The march and its secant refinement: the UV where the view ray meets the height field, the
  // height z there and the step count used. False (sp unchanged) when there is nothing to march.
  bool march(const ShadingPoint& sp, const Shell& shell, vec2* uvHit, float* zHit,
             int* stepsUsed) const {
    const float cosView = glm::dot(sp.wo, sp.n);
    if (!(cosView > 0.0f) || !(shell.hi > shell.lo)) return false;
    // Directions within 3° of the horizon would march across the whole texture.
    const float cosClamped = std::max(cosView, 0.05f);
    vec2 perHeight;  // UV per unit of height, toward the viewer
    if (!heightshading::uvOffset(sp, (sp.wo - sp.n * cosView) / cosClamped, &perHeight))
      return false;
    const float lengthUv = glm::length(perHeight) * (shell.hi - shell.lo);
    const float footprint = std::max({shell.pixelSize, height_->featureSize(), 1e-6f});
    const float wanted = std::ceil(lengthUv / footprint);
    const int steps = int(std::clamp(std::isfinite(wanted) ? wanted : float(maxSteps_),
                                     float(minSteps_), float(maxSteps_)));
    *stepsUsed = steps;

    auto uvAt = [&](float z) { return sp.uv + perHeight * z; };
    float zPrev = shell.hi, fPrev = zPrev - shell.at(uvAt(zPrev));
    if (!std::isfinite(fPrev)) return false;
    if (fPrev <= 0.0f) {  // the top of the shell is already inside the relief
      *uvHit = uvAt(zPrev);
      *zHit = zPrev;
      return true;
    }
    for (int i = 1; i <= steps; ++i) {
      const float z = shell.hi - (shell.hi - shell.lo) * float(i) / float(steps);
      const float f = z - shell.at(uvAt(z));
      if (!std::isfinite(f)) return false;
      if (f <= 0.0f) {
        // Secant between the last two steps: where z − h(uv(z)) crosses 0.
        const float t = fPrev / (fPrev - f);
        const float zStar = zPrev + (z - zPrev) * std::clamp(t, 0.0f, 1.0f);
        *uvHit = uvAt(zStar);
        *zHit = zStar;
        return true;
      }
      zPrev = z;
      fPrev = f;
    }
    *uvHit = uvAt(shell.lo);  // h ≥ lo everywhere, so only round-off ends here
    *zHit = shell.lo;
    return true;
  }

  const HeightField* height_ = nullptr;
  int minSteps_ = 8, maxSteps_ = 64;
  bool selfShadow_ = true;
  bool hasRange_ = false;
  float lo_ = 0.0f, hi_ = 0.0f;
  heightshading::BumpSettings settings_;
  normalfix::Options fixes_;
};

}  // namespace

RELIEF_REGISTER_MATERIAL(PomMaterial,
                         "parallax occlusion mapping: marches the view ray through the height "
                         "field and shades the wrapped material where it meets it",
                         kParamGroups, kExample)

// `parallax`: parallax mapping (Kaneko et al. 2001; offset limiting: Welsh 2004) as a wrapper
// material, on the same height field and scale as `bump`, `normalmap` and displacement ("Parallax
// Mapped" in the comparison of the CS300 course slides "Bump Mapping & Normal Mapping"). The hit
// is on the base surface, but the relief raises the true surface to P + h N̂: a ray that reaches
// the base at P crossed the raised surface earlier, nearer the viewer. Parallax mapping guesses
// where from the height at the hit alone, moving the point seen toward the viewer along the
// tangent plane by Δ = h(uv) · wo_t / (wo · N̂) (wo_t: wo's tangential part), or by
// Δ = h(uv) · wo_t with "offset_limit" (the shift never exceeds |h|, which tames grazing views),
// and shades the wrapped material at uv + Δ with the bump normal there: its textures shift too.
// It cannot do silhouettes, occlusion (one guess, no search: steep or tall relief smears; see
// `pom`) or shadows of the relief; head-on (wo = N̂) it is exactly bump mapping.
//
// Parameters: kParamGroups below — its own, the height's slopes (heightshading::kSlopeParams)
// and the fixes (normalfix::kFixParams); `relief plugins --doc parallax` prints them.
// Scene example: kExample below; with `--relief parallax` the renderer builds the same from a
// relief, options in its "parallax" object.
#include <relief/height_shading.h>
#include <relief/plugin.h>

#include <cmath>

#include "shared/normal_fixes.h"
#include "shared/wrapping_material.h"

namespace {

constexpr relief::ParamDoc kParams[] = {
    {"height", "height field", "required", "h(u, v) in scene units, as for `bump`"},
    {"material", "material", "required", "the material shaded at the shifted UV"},
    {"offset_limit", "bool", "true",
     "shift by h · wo_t (Welsh 2004) instead of h · wo_t / (wo · N̂), whose 1/(wo · N̂) is capped at "
     "20"},
};
constexpr relief::ParamGroup kParamGroups[] = {relief::paramGroup("", kParams),
                                               relief::heightshading::kSlopeGroup,
                                               relief::normalfix::kFixGroup};

constexpr char kExample[] = R"({
  "materials": {
    "clay": {"type": "diffuse", "color": 0.8},
    "tiles": {"type": "parallax", "material": "clay", "offset_limit": false,
              "height": {"type": "image", "file": "textures/tiles.png", "scale": 0.02}}
  }
})";

using namespace relief;

class ParallaxMaterial final : public WrappingMaterial {
 public:
  explicit ParallaxMaterial(const Params& params) {
    height_ = params.getHeight("height");
    if (!height_) params.fail("'" RELIEF_PLUGIN_NAME "' needs a \"height\" field");
    readWrapped(params, RELIEF_PLUGIN_NAME, "shades");
    offsetLimit_ = params.getBool("offset_limit", true);
    settings_ = heightshading::BumpSettings::fromParams(params);
    fixes_ = normalfix::Options::fromParams(params);
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    if (!sp.hasUV) return nested_->bsdf(sp, arena);
    ShadingPoint shifted = sp;
    shifted.uv = sp.uv + shift(sp);
    vec3 normal, tangent;
    if (heightshading::bumpNormal(*height_, shifted, settings_, &normal, &tangent) !=
        heightshading::BumpResult::kBumped)
      return nested_->bsdf(sp, arena);
    return normalfix::shadePerturbed(*nested_, shifted, normal, tangent, fixes_, arena);
  }

 private:
  // Δ in UV; zero when it cannot be found (viewer below the surface, degenerate UVs).
  vec2 shift(const ShadingPoint& sp) const {
    const float cosView = glm::dot(sp.wo, sp.n);
    if (!(cosView > 0.0f)) return vec2(0.0f);
    vec2 duvdx, duvdy;
    heightshading::footprint(sp, &duvdx, &duvdy);
    float h = height_->eval(sp.uv, duvdx, duvdy);
    if (sp.hasGeometryHeight) h -= sp.geometryHeight;
    if (!std::isfinite(h)) return vec2(0.0f);
    const vec3 tangential = sp.wo - sp.n * cosView;
    // Without the limit, 1/(wo·N) is capped at 20 (wo 87° from N) so the shift stays finite.
    const float perHeight = offsetLimit_ ? 1.0f : 1.0f / std::max(cosView, 0.05f);
    vec2 duv;
    if (!heightshading::uvOffset(sp, tangential * (h * perHeight), &duv)) return vec2(0.0f);
    return duv;
  }

  const HeightField* height_ = nullptr;
  bool offsetLimit_ = true;
  heightshading::BumpSettings settings_;
  normalfix::Options fixes_;
};

}  // namespace

RELIEF_REGISTER_MATERIAL(ParallaxMaterial,
                         "parallax mapping: shades the wrapped material at the UV shifted "
                         "toward the viewer by the height, with its bump normal",
                         kParamGroups, kExample)

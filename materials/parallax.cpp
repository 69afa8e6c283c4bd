// `parallax`: parallax mapping (Kaneko et al. 2001; offset limiting: Welsh 2004) as a wrapper
// material — the seed slides' "Parallax Mapping" in the "Comparison" line-up, on the same
// height field and scale as `bump`, `normalmap` and displacement.
//
// The hit is on the base surface, but the relief raises the true surface to P + h N̂: a ray
// that reaches the base at P crossed the raised surface earlier, nearer the viewer. Parallax
// mapping guesses where, from the height at the hit alone: the point seen is moved toward the
// viewer along the tangent plane by
//     Δ = h(uv) · wo_t / (wo · N̂)      ("offset_limit": false; wo_t: wo's tangential part), or
//     Δ = h(uv) · wo_t                 ("offset_limit": true, default: the shift never exceeds
//                                        |h|, which tames grazing views where 1/(wo·N̂) blows up),
// and the wrapped material is shaded at uv' = uv + Δ in UV (Δ = a P_u + b P_v solved in the
// tangent plane), with the bump normal of the same height at uv' (bump's options apply) and
// bump's failure fixes. Its textures shift too: that is the point of the method.
//
// Cannot do: silhouettes (the outline is the base surface's), occlusion (one guess, no search:
// steep or tall relief smears; see `pom`), shadows of the relief on itself or others.
// Head-on (wo = N̂) it is exactly bump mapping.
//
// Parameters: "height" (required), "material" (required), "offset_limit" (default true), and
// bump's "difference", "step", "derivatives", "normal_variation", "use_gradient", "model",
// "tangent_facet", "flip_invalid", "terminator", "valid_reflection", "leak_guard".
// In a scene the renderer builds it from a relief with `--relief parallax`; options go in the
// relief's "parallax" object:
//     "relief": {"height": "tiles.png", "scale": 0.05, "parallax": {"offset_limit": false}}
// or directly:
//     {"type": "parallax", "height": {"type": "bumps"}, "material": {"type": "diffuse"}}
#include <relief/height_shading.h>
#include <relief/normal_fixes.h>
#include <relief/plugin.h>

#include <cmath>

namespace {

using namespace relief;

class ParallaxMaterial final : public Material {
 public:
  explicit ParallaxMaterial(const Params& params) {
    height_ = params.getHeight("height");
    if (!height_) params.fail("'parallax' needs a \"height\" field");
    nested_ = params.getMaterial("material");
    if (!nested_) params.fail("'parallax' needs the \"material\" it shades");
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

  Color emission(const ShadingPoint& sp) const override { return nested_->emission(sp); }
  bool isEmissive() const override { return nested_->isEmissive(); }
  Color averageEmission() const override { return nested_->averageEmission(); }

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
  const Material* nested_ = nullptr;
  bool offsetLimit_ = true;
  heightshading::BumpSettings settings_;
  normalfix::Options fixes_;
};

}  // namespace

RELIEF_REGISTER_MATERIAL(ParallaxMaterial, "parallax",
                         "parallax mapping: shades the wrapped material at the UV shifted "
                         "toward the viewer by the height, with its bump normal")

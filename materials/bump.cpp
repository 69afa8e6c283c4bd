// `bump`: Blinn's bump mapping (1978) as a wrapper material — implements the seed slides'
// section "Bump Mapping (cont'd)" (P' = P + B N, N' = P'_u × P'_v), in pbrt-v4's BumpMap form.
//
// The wrapped material is shaded with the normal of the *displaced* surface
//     P'(u, v) = P(u, v) + h(u, v) N̂(u, v)
// whose partial derivatives are
//     P'_u = P_u + h_u N̂ + h N̂_u,    P'_v = P_v + h_v N̂ + h N̂_v,    N' = normalize(P'_u × P'_v),
// while the geometry stays flat: silhouettes and shadows do not change (the slides' "illusion
// breaks around the silhouette"), which is what the bump / normal map / displacement
// comparison is about.
//
// How this relates to the slides. With N̂_u = N̂_v = 0 (the slides' simplification, selected by
// "normal_variation": false) the cross product expands *exactly* (the h_u h_v N̂ × N̂ term is 0):
//     P'_u × P'_v = P_u × P_v + h_u (N̂ × P_v) − h_v (N̂ × P_u),
// i.e. the slides' N' = N + B_u (N × P_v) − B_v (N × P_u) with N = P_u × P_v as the base term
// and the *unit* normal in the two cross products. The slides write the unnormalised N in both
// places, which is the same thing only when |P_u × P_v| = 1; otherwise the bump amplitude
// would scale with the parametrisation's area stretch. The terms the slides drop, h N̂_u and
// h N̂_v, are first order in h: they matter on curved meshes with smooth normals when h is not
// small against the radius of curvature ("normal_variation": true, the default, uses them with
// N̂_u = sp.dndu minus its normal component, the derivative of the *normalised* normal when the
// interpolated normal has unit length, exactly so at the vertices).
//
// Details:
//  * P_u, P_v are sp.dpdu, sp.dpdv with their components along sp.n removed, so that a
//    constant height gives back sp.n on smooth-normal meshes (where dpdu × dpdv ∝ ng ≠ n).
//    Their lengths are kept: a height in scene units tilts the normal by h_u / |P_u|.
//  * N' is put on the side of sp.n through the sign of (P_u × P_v)·n, not by a dot product
//    with sp.n, so mirrored UV islands (P_u × P_v ∥ −n) and strong slopes both keep their side.
//  * With "derivatives": "finite", h_u, h_v by finite differences in UV: "central" (default, second order)
//    (h(u+Δu) − h(u−Δu)) / 2Δu or "forward" (first order) (h(u+Δu) − h(u)) / Δu. The step is
//    "step" when given, else Δu = ½(|du/dx| + |du/dy|) (likewise Δv) from the ray
//    differentials — the pixel footprint, so the derivative sees the same detail the filtered
//    lookups do. Without differentials (sp.hasDifferentials false, or values that are 0 or
//    not finite) the step is the height field's featureSize(). Steps are clamped to ≥ 1e-5 in UV:
//    below that the difference of two floats of similar size is mostly round-off. "use_gradient":
//    true uses HeightField::gradient when the field has an exact one (procedural fields; for
//    tests).
//  * "derivatives": "filtered" (default) | "finite" (the above; also the default when "step"
//    or "difference" is given): h_u, h_v are the derivatives of the filtered lookup itself,
//    returned by the same lookup as h (one instead of four or five: 0.64–0.86× the render
//    time of finite differences on the flagship, the same error against displacement); fields that cannot
//    differentiate their lookup (procedural ones) use finite differences. Where the map is magnified (bicubic) it is the
//    slope "central" finds, to under 1%; where it is minified, the MIP levels' slopes
//    interpolated like the heights (mean 2%, worst 3.5% of the largest slope from "central"
//    at 2 texels per pixel: tests/textures/height_fields_test.cpp).
//  * Every height lookup is filtered over the hit's footprint (sp.duvdx(), sp.duvdy()); a
//    non-finite footprint becomes a point lookup.
//  * The shading frame's s follows P'_u, so anisotropic materials turn with the bumps.
//    dpdu/dpdv, uv and the tangent of the copy handed to the wrapped material are the
//    surface's own, so a nested wrapper sees the same parametrisation.
//
// Failure fixes (step 6: relief/normal_fixes.h). Classic bump mapping fails in known ways: N'
// can turn away from the viewer (wo above sp.n but below N': the wrapped BSDF returns black at
// grazing views), a lobe around a tilted N' reaches below the surface (light leaks), and a
// normal tilted toward a light the surface cannot see gives hard, faceted shadow edges (the
// bump terminator). Each remedy is an option named after its source; those that measure closer to
// displacement (scenes/studies/failure-modes.json) are on by default:
//   "model"             "classic" (N' is the shading normal) | "microfacet" (Schüssler et al.
//                       2017: N' is one facet of a microsurface with a tangent facet; energy
//                       conserving, no black pixels, no leaks; noisier and slower; the classic
//                       fixes below do not apply to it)                      default "classic"
//   "tangent_facet"     microfacet only: "mirror" (the paper's explicit variant) | "same"
//                       (the wrapped BSDF on the tangent facet too)          default "mirror"
//   "flip_invalid"      Schüssler et al. 2017 §3 / Mitsuba 3: when wo is below N', mirror N'
//                       about sp.n                                                default true
//   "terminator"        "none" | "conty" (Conty Estevez, Pierce, Kulla 2019, Ray Tracing Gems
//                       ch. 12: the bumps shadow each other as microfacets) | "chiang" (Chiang,
//                       Li, Burley 2019): a shadowing factor that takes the response to 0
//                       continuously at sp.n's horizon (soft terminator); off by default, as
//                       both measure further from displacement                   default "none"
//   "valid_reflection"  Cycles' ensure_valid_reflection (Keller et al. 2017): bend N' so that
//                       the mirror reflection of wo stays above ng                default true
//   "leak_guard"        Mitsuba 3: no light from directions on different sides of sp.n and N'
//                                                                                 default true
// In a scene: "relief": {"height": ..., "bump": {"terminator": "conty"}, "normal": {"model":
// "microfacet"}}. Formulas, defaults and why they are the defaults: relief/normal_fixes.h and
// relief/microfacet_normal_mapping.h. With every fix off ("flip_invalid": false, "terminator":
// "none", "valid_reflection": false, "leak_guard": false) N' is kept as is, the classic
// artefacts included. Only a normal that is not finite or has zero length is replaced, by
// sp.n, so no NaN reaches the BSDF.
//
// Missing UVs (sp.hasUV false) or a degenerate parametrisation (P_u, P_v parallel or zero):
// the height field cannot be differentiated, so the surface is shaded unbumped and a warning
// naming the object is printed once.
//
// On the hybrid method's coarse displaced mesh (sp.hasGeometryHeight) the normal is perturbed
// by the height the mesh misses, h − h_geometry. The computation is in relief/height_shading.h,
// shared with `parallax` and `pom`.
#include <relief/height_shading.h>
#include <relief/normal_fixes.h>
#include <relief/object_warnings.h>
#include <relief/plugin.h>

namespace {

using namespace relief;

enum Problem : uint32_t { kNoUV = 0, kDegenerateUV = 1 };

class BumpMaterial final : public Material {
 public:
  explicit BumpMaterial(const Params& params) {
    height_ = params.getHeight("height");
    if (!height_) params.fail("'bump' needs a \"height\" field");
    nested_ = params.getMaterial("material");
    if (!nested_) params.fail("'bump' needs the \"material\" it perturbs");
    settings_ = heightshading::BumpSettings::fromParams(params);
    fixes_ = normalfix::Options::fromParams(params);
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    if (!sp.hasUV) {
      warnings_.warn(kNoUV, sp.objectId,
                     "has no UVs: the height field cannot be looked up, shading it unbumped");
      return nested_->bsdf(sp, arena);
    }
    vec3 normal, tangent;
    if (heightshading::bumpNormal(*height_, sp, settings_, &normal, &tangent) !=
        heightshading::BumpResult::kBumped) {
      warnings_.warn(kDegenerateUV, sp.objectId,
                     "has degenerate UVs (dP/du, dP/dv parallel, zero or not finite): "
                     "shading it unbumped");
      return nested_->bsdf(sp, arena);
    }
    // The wrapped material sees N' (after the fixes) with its frame's s along P'_u.
    return normalfix::shadePerturbed(*nested_, sp, normal, tangent, fixes_, arena);
  }

  Color emission(const ShadingPoint& sp) const override { return nested_->emission(sp); }
  bool isEmissive() const override { return nested_->isEmissive(); }
  Color averageEmission() const override { return nested_->averageEmission(); }

 private:
  const HeightField* height_ = nullptr;
  const Material* nested_ = nullptr;
  heightshading::BumpSettings settings_;
  normalfix::Options fixes_;
  ObjectWarnings warnings_{"bump"};
};

}  // namespace

RELIEF_REGISTER_MATERIAL(BumpMaterial, "bump",
                         "Blinn bump mapping: shades the wrapped material with the normal of "
                         "the surface displaced by a height field")

// `normalmap`: shades the wrapped material with a normal read from a texture — implements the
// seed slides' "Normal Mapping" sections I (the stored encoding R = 255·½(N_x + 1), so
// n = 2c − 1) and III "Tangent Space" (the TBN matrix [T B N] taking a tangent-space normal to
// model space), with glTF's conventions for the details the slides leave open.
//
// Tangent space (default, "space": "tangent"):
//   n_ts = 2c − 1 from the *linear* texel (data texture: no sRGB decoding), then
//   n_ts.xy *= "scale" (glTF normalTexture.scale), n_ts.y = −n_ts.y for "convention":
//   "directx" (green = −Y; "opengl"/glTF is +Y). The frame at the hit:
//   * T: sp.tangent.xyz when the host supplies per-vertex tangents (sp.tangent.w ≠ 0: glTF
//     TANGENT, or the slides' per-vertex average of the per-triangle solutions), else sp.dpdu
//     — the per-triangle solution of the slides' P = s1 T + t1 B, Q = s2 T + t2 B.
//   * T is made orthogonal to N = sp.n (Gram-Schmidt) and unit length, and B = (N × T)·w with
//     w = sp.tangent.w, or, from dpdu, w = sign((N × dP/du)·(−dP/dv)): the glTF bitangent
//     points toward *decreasing* v (v runs down the image, +Y is up), so a mirrored UV island
//     (dP/du reversed) gets w = −1 and the same world-space result on both sides of the seam.
//   * N_world = normalize(T x + B y + N z).
//   The slides keep T and B unnormalised "as they contain the scaling (bumpiness)"; glTF and
//   MikkTSpace bakers, whose maps this reads, expect the orthonormal frame used here, and
//   "scale" is the explicit bumpiness control. A map made from a height field by the slides'
//   section I formula matches `bump` when its constant is a = W / (2 |dP/du|) for a W-texel-wide
//   map and square texels on the surface (see tests/relief); `--relief normal` bakes its map
//   against each mesh instead (renderer/src/scene/mesh_normal_map.h), which matches `bump` on
//   any UV layout.
// Object space ("space": "object"): n = 2c − 1 is the normal itself ("scale" and
//   "convention" do not apply). It is taken as a *world*-space normal: ShadingPoint carries no
//   object-to-world transform, so this is right only for instances with an identity (or pure
//   translation) transform; rotated instances would need the host to transform it. It is put on
//   the side of sp.n (which follows the triangle winding), since the map knows no winding.
//
// Lookups are filtered over the hit's footprint (sp.duvdx(), sp.duvdy()); a non-finite
// footprint becomes a point lookup. The shading frame's s follows T.
//
// Robustness: degenerate UVs (dpdu zero, NaN, or parallel to N) fall back to the tangent of
// Frame::fromNormal(sp.n), which is arbitrary but finite; a normal that comes out non-finite or
// zero (a texel of (0.5, 0.5, 0.5), say) is replaced by sp.n. No NaN reaches the wrapped BSDF.
// A texel pointing below the surface (n_ts.z < 0) is kept (garbage in the map shows as such)
// unless a fix below replaces it.
// Missing UVs: the map cannot be looked up; the surface is shaded with sp unchanged and a
// warning naming the object is printed once.
//
// Failure fixes (step 6: relief/normal_fixes.h). A mapped normal can face away from the viewer
// (black pixels at grazing views), tilt a lobe below the surface (light leaks), or see a light
// the surface cannot (the bump terminator: hard, faceted shadow edges); steep maps gain or
// lose energy. Each remedy is an option named after its source; those that measure closer to
// displacement (scenes/studies/failure-modes.json) are on by default:
//   "model"             "classic" (the mapped normal is the shading normal) | "microfacet"
//                       (Schüssler et al. 2017: the mapped normal is one facet of a
//                       microsurface with a tangent facet; energy conserving, no black pixels,
//                       no leaks; noisier and slower; the classic fixes below do not apply to
//                       it)                                                  default "classic"
//   "tangent_facet"     microfacet only: "mirror" (the paper's explicit variant) | "same"
//                       (the wrapped BSDF on the tangent facet too)          default "mirror"
//   "flip_invalid"      Schüssler et al. 2017 §3 / Mitsuba 3: when wo is below the mapped
//                       normal, mirror it about sp.n (sp.n itself if that fails too) default true
//   "terminator"        "none" | "conty" (Conty Estevez, Pierce, Kulla 2019, Ray Tracing Gems
//                       ch. 12: the bumps shadow each other as microfacets) | "chiang" (Chiang,
//                       Li, Burley 2019): a shadowing factor that takes the response to 0
//                       continuously at sp.n's horizon (soft terminator); off by default, as
//                       both measure further from displacement                   default "none"
//   "valid_reflection"  Cycles' ensure_valid_reflection (Keller et al. 2017): bend the normal
//                       so that the mirror reflection of wo stays above ng        default true
//   "leak_guard"        Mitsuba 3: no light from directions on different sides of sp.n and the
//                       mapped normal                                             default true
// In a scene: "relief": {"height": ..., "bump": {"terminator": "conty"}, "normal": {"model":
// "microfacet"}}. Formulas, defaults and why they are the defaults: relief/normal_fixes.h and
// relief/microfacet_normal_mapping.h. With every fix off the mapped normal is used as is.
#include <relief/normal_fixes.h>
#include <relief/object_warnings.h>
#include <relief/plugin.h>
#include <relief/tangent_frame.h>

#include <cmath>
#include <string>

namespace {

using namespace relief;

bool isFinite(const vec2& v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}

class NormalMapMaterial final : public Material {
 public:
  explicit NormalMapMaterial(const Params& params) {
    normals_ = params.getDataTexture("normals", Color(0.5f, 0.5f, 1.0f));
    nested_ = params.getMaterial("material");
    if (!nested_) params.fail("'normalmap' needs the \"material\" it perturbs");
    const std::string space = params.getString("space", "tangent");
    if (space == "tangent") {
      objectSpace_ = false;
    } else if (space == "object") {
      objectSpace_ = true;
    } else {
      params.fail("'space' must be \"tangent\" or \"object\", got \"" + space + "\"");
    }
    const std::string convention = params.getString("convention", "opengl");
    if (convention == "opengl") {
      directX_ = false;
    } else if (convention == "directx") {
      directX_ = true;
    } else {
      params.fail("'convention' must be \"opengl\" or \"directx\", got \"" + convention + "\"");
    }
    scale_ = params.getFloat("scale", 1.0f);
    if (objectSpace_ && (params.has("scale") || params.has("convention")))
      params.warn("'scale' and 'convention' apply to tangent-space maps only; ignored");
    fixes_ = normalfix::Options::fromParams(params);
  }

  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    if (!sp.hasUV) {
      warnings_.warn(0, sp.objectId,
                     "has no UVs: the normal map cannot be looked up, shading it unmapped");
      return nested_->bsdf(sp, arena);
    }
    vec3 tangent;
    const vec3 normal = perturbedNormal(sp, &tangent);
    // The wrapped material sees the mapped normal (after the fixes) with its frame's s along T.
    return normalfix::shadePerturbed(*nested_, sp, normal, tangent, fixes_, arena);
  }

  Color emission(const ShadingPoint& sp) const override { return nested_->emission(sp); }
  bool isEmissive() const override { return nested_->isEmissive(); }
  Color averageEmission() const override { return nested_->averageEmission(); }

 private:
  vec3 perturbedNormal(const ShadingPoint& sp, vec3* tangent) const {
    vec2 duvdx = sp.duvdx(), duvdy = sp.duvdy();
    if (!sp.hasDifferentials || !isFinite(duvdx) || !isFinite(duvdy)) duvdx = duvdy = vec2(0.0f);
    const vec3 texel = vec3(normals_->eval(sp.uv, duvdx, duvdy));
    vec3 stored = 2.0f * texel - 1.0f;

    vec3 normal;
    if (objectSpace_) {
      normal = stored;
      if (glm::dot(normal, sp.n) < 0.0f) normal = -normal;
      *tangent = sp.dpdu;  // fromNormalTangent falls back by itself when this is degenerate
    } else {
      stored.x *= scale_;
      stored.y *= directX_ ? -scale_ : scale_;
      const TangentBasis tbn = tangentBasis(sp);
      normal = tbn.t * stored.x + tbn.b * stored.y + tbn.n * stored.z;
      *tangent = tbn.t;
    }
    const float len2 = glm::dot(normal, normal);
    if (!(len2 > 0.0f) || !std::isfinite(len2)) return sp.n;
    return normal / std::sqrt(len2);
  }

  const Texture* normals_ = nullptr;
  const Material* nested_ = nullptr;
  float scale_ = 1.0f;
  bool directX_ = false;
  bool objectSpace_ = false;
  normalfix::Options fixes_;
  ObjectWarnings warnings_{"normalmap"};
};

}  // namespace

RELIEF_REGISTER_MATERIAL(NormalMapMaterial, "normalmap",
                         "Normal mapping: shades the wrapped material with a normal from a "
                         "tangent- or object-space normal texture")

// `normalmap`: normal mapping as a wrapper material. The wrapped material is shaded with a
// normal read from a texture (the sections "Normal Mapping" of the CS300 course slides "Bump
// Mapping & Normal Mapping", with glTF's conventions for what the slides leave open): in
// tangent space (default), n = 2c − 1 from the *linear* texel, its x and y scaled by "scale"
// (glTF normalTexture.scale) and y negated for "convention": "directx", then taken to the world
// by the frame [T B N] of relief/tangent_frame.h, the one `relief bake` writes maps in; in
// object space, n = 2c − 1 is the normal itself, taken as a world-space normal (right only for
// instances with an identity or translation transform: ShadingPoint carries no transform) and
// put on the side of sp.n, since the map knows no winding. A normal that comes out not finite
// or zero (a texel of (0.5, 0.5, 0.5), say) is replaced by sp.n; a texel pointing below the
// surface is kept (garbage in the map shows as such) unless a fix replaces it. Without UVs the
// map cannot be looked up: the surface is shaded unmapped, with one warning per object. The
// fixes for a mapped normal that fails are in shared/normal_fixes.h; how the maps relate to
// `bump`, and why the frame is orthonormal, in docs/bump-mapping.md.
//
// Parameters: kParamGroups below — its own and the fixes (normalfix::kFixParams);
// `relief plugins --doc normalmap` prints them.
// Scene example: kExample below; with `--relief normal` the renderer bakes the map from a
// relief's height and builds the same, options in its "normal" object.
#include <relief/plugin.h>
#include <relief/tangent_frame.h>

#include <cmath>
#include <string>

#include "shared/normal_fixes.h"
#include "shared/object_warnings.h"
#include "shared/wrapping_material.h"

namespace {

constexpr relief::ParamDoc kParams[] = {
    {"normals", "data texture", "[0.5, 0.5, 1]",
     "the normal map, linear (no sRGB decoding): {\"texture\": \"file.png\"}"},
    {"material", "material", "required", "the material shaded with the mapped normal"},
    {"space", "string", "\"tangent\"",
     "\"tangent\" (relief/tangent_frame.h) or \"object\" (world-space normals)"},
    {"convention", "string", "\"opengl\"",
     "tangent space: green is +Y (\"opengl\", glTF) or −Y (\"directx\")"},
    {"scale", "float", "1",
     "tangent space: multiplies the normal's x and y (glTF normalTexture.scale)"},
};
constexpr relief::ParamGroup kParamGroups[] = {relief::paramGroup("", kParams),
                                               relief::normalfix::kFixGroup};

constexpr char kExample[] = R"({
  "materials": {
    "clay": {"type": "diffuse", "color": 0.8},
    "tiled": {"type": "normalmap", "normals": {"texture": "tiles_normal.png"},
              "convention": "directx", "scale": 0.5, "material": "clay"}
  }
})";

using namespace relief;

bool isFinite(const vec2& v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}

class NormalMapMaterial final : public WrappingMaterial {
 public:
  explicit NormalMapMaterial(const Params& params) {
    normals_ = params.getDataTexture("normals", Color(0.5f, 0.5f, 1.0f));
    readWrapped(params, RELIEF_PLUGIN_NAME, "perturbs");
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
  float scale_ = 1.0f;
  bool directX_ = false;
  bool objectSpace_ = false;
  normalfix::Options fixes_;
  ObjectWarnings warnings_{RELIEF_PLUGIN_NAME};
};

}  // namespace

RELIEF_REGISTER_MATERIAL(NormalMapMaterial,
                         "Normal mapping: shades the wrapped material with a normal from a "
                         "tangent- or object-space normal texture",
                         kParamGroups, kExample)

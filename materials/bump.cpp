// `bump`: Blinn's bump mapping (1978) as a wrapper material. The wrapped material is shaded
// with the normal of the surface displaced by a height field, P' = P + h N̂ (the section
// "Bump Mapping" of the CS300 course slides "Bump Mapping & Normal Mapping", in pbrt-v4's
// BumpMap form), while the geometry stays flat: silhouettes and shadows do not change, which
// is what the bump / normal map / displacement comparison is about. The normal, its
// derivation and the slope options are in relief/height_shading.h; the fixes for the ways a
// perturbed normal fails (black pixels at grazing views, light leaks, the bump terminator) in
// shared/normal_fixes.h; the course's formula and the measurements in docs/bump-mapping.md.
// Without UVs, or with a degenerate parametrisation (P_u, P_v parallel or zero), the height
// cannot be differentiated: the surface is shaded unbumped, with one warning per object. On the
// hybrid method's coarse displaced mesh (sp.hasGeometryHeight) the normal is perturbed by the
// height the mesh misses, h − h_geometry.
//
// Parameters: kParamGroups below — its own, the height's slopes (heightshading::kSlopeParams)
// and the fixes (normalfix::kFixParams); `relief plugins --doc bump` prints them.
// Scene example: kExample below; with `--relief bump` the renderer builds the same from a
// relief, options in its "bump" object.
#include <relief/height_shading.h>
#include <relief/plugin.h>

#include "shared/normal_fixes.h"
#include "shared/object_warnings.h"
#include "shared/wrapping_material.h"

namespace {

constexpr relief::ParamDoc kParams[] = {
    {"height", "height field", "required",
     "h(u, v) in scene units: \"file.png\" or {\"type\": \"image\" | \"sines\" | \"bumps\" | "
     "\"noise\" | \"constant\", ...}"},
    {"material", "material", "required", "the material shaded with the bumped normal"},
};
constexpr relief::ParamGroup kParamGroups[] = {relief::paramGroup("", kParams),
                                               relief::heightshading::kSlopeGroup,
                                               relief::normalfix::kFixGroup};

constexpr char kExample[] = R"({
  "materials": {
    "clay": {"type": "diffuse", "color": 0.8},
    "bumpy_clay": {"type": "bump", "material": "clay", "terminator": "conty",
                   "height": {"type": "image", "file": "textures/tiles.png", "scale": 0.02}}
  }
})";

using namespace relief;

enum Problem : uint32_t { kNoUV = 0, kDegenerateUV = 1 };

class BumpMaterial final : public WrappingMaterial {
 public:
  explicit BumpMaterial(const Params& params) {
    height_ = params.getHeight("height");
    if (!height_) params.fail("'" RELIEF_PLUGIN_NAME "' needs a \"height\" field");
    readWrapped(params, RELIEF_PLUGIN_NAME, "perturbs");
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

 private:
  const HeightField* height_ = nullptr;
  heightshading::BumpSettings settings_;
  normalfix::Options fixes_;
  ObjectWarnings warnings_{RELIEF_PLUGIN_NAME};
};

}  // namespace

RELIEF_REGISTER_MATERIAL(BumpMaterial,
                         "Blinn bump mapping: shades the wrapped material with the normal of "
                         "the surface displaced by a height field",
                         kParamGroups, kExample)

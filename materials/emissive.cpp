// `emissive`: an area light's surface. Any mesh with this material is a light source: it emits
// a constant radiance and is black to incoming light (bsdf() returns null), which is what a
// physical emitter of unknown reflectance would look like and keeps emitters out of the
// BSDF-sampling code path. One-sided emitters emit toward the side the geometric normal (the
// triangle winding) points to; sp.frontFace tells which side the viewer is on.
// averageEmission() is the emitted radiance itself (uniform over the surface); a two-sided
// light emits that from each side.
//
// Parameters: kParams below (`relief plugins --doc emissive` prints them).
// Scene example: kExample below.
#include <relief/plugin.h>

namespace relief {
namespace {

constexpr ParamDoc kParams[] = {
    {"radiance", "colour", "1", "emitted radiance, linear RGB, >= 0"},
    {"scale", "float", "1", "multiplies radiance (>= 0), handy for exposure"},
    {"two_sided", "bool", "false", "emit from the back of the geometry too"},
};
constexpr ParamGroup kParamGroups[] = {paramGroup("", kParams)};

constexpr char kExample[] = R"({
  "materials": {
    "ceiling_light": {"type": "emissive", "radiance": [1.0, 0.9, 0.8], "scale": 20},
    "panel": {"type": "emissive", "radiance": 5, "two_sided": true}
  }
})";

class EmissiveMaterial final : public Material {
 public:
  explicit EmissiveMaterial(const Params& params) {
    const Color radiance = params.getColor("radiance", Color(1));
    const float scale = params.getFloat("scale", 1.0f);
    twoSided_ = params.getBool("two_sided", false);
    if (radiance.x < 0 || radiance.y < 0 || radiance.z < 0)
      params.fail("'radiance' must be >= 0 in every channel");
    if (scale < 0) params.fail("'scale' must be >= 0");
    radiance_ = radiance * scale;
  }

  const Bsdf* bsdf(const ShadingPoint&, Arena&) const override { return nullptr; }
  Color emission(const ShadingPoint& sp) const override {
    return sp.frontFace || twoSided_ ? radiance_ : Color(0);
  }
  bool isEmissive() const override { return true; }
  Color averageEmission() const override { return radiance_; }

 private:
  Color radiance_{1};
  bool twoSided_ = false;
};

}  // namespace
}  // namespace relief

RELIEF_REGISTER_MATERIAL(relief::EmissiveMaterial,
                         "area light: constant radiance, one- or two-sided, no scattering",
                         relief::kParamGroups, relief::kExample)

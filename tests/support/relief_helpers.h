// Test helpers for the relief wrapper materials (bump, normalmap): hand-built shading points,
// analytic height fields, in-memory textures and a ParamContext that serves them, so the
// wrappers can be tested without image files or the scene loader.
#pragma once
#include <relief/plugin.h>

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "plugins/json_params.h"
#include "plugins/registry.h"

namespace relief::test {

// A hit on the plane z = 0 with N = (0, 0, 1), dP/du = (lu, 0, 0), dP/dv = (0, lv, 0) (negative
// lengths mirror the parametrisation), viewed from wo = normalize(0.3, -0.2, 1); the frame is
// the host's (s along dpdu). footprint > 0 sets ray differentials du/dx = dv/dy = footprint.
ShadingPoint planePoint(const vec2& uv, float lu = 1.0f, float lv = 1.0f, float footprint = 0.0f);

// Angle between two directions in degrees, accurate for tiny angles (atan2 of |a×b| and a·b).
double angleDegrees(const glm::dvec3& a, const glm::dvec3& b);
inline double angleDegrees(const vec3& a, const vec3& b) {
  return angleDegrees(glm::dvec3(a), glm::dvec3(b));
}

bool isFinite(const vec3& v);

// h(u, v) from a function evaluated in double; optional exact gradient.
class FunctionHeight final : public HeightField {
 public:
  using Fn = std::function<double(double, double)>;
  using GradFn = std::function<glm::dvec2(double, double)>;
  FunctionHeight(Fn h, GradFn gradient, float featureSize, std::string name);
  float eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const override;
  bool gradient(const vec2& uv, vec2* dhduv) const override;
  // With `filteredLookup` set, answers like an image field: the value and exact gradient in
  // one lookup (recorded in evaluatedAt, like eval).
  bool evalWithGradient(const vec2& uv, const vec2& duvdx, const vec2& duvdy, float* h,
                        vec2* dhduv) const override;
  float featureSize() const override { return featureSize_; }
  const char* describe() const override { return name_.c_str(); }

  mutable bool filteredLookup = false;
  // Footprint passed to the last eval (to check that lookups are filtered).
  mutable vec2 lastDuvdx{0}, lastDuvdy{0};
  mutable std::vector<vec2> evaluatedAt;  // every uv looked up, in order

 private:
  mutable std::mutex record_;  // eval is called from many threads (dicing, renders)
  Fn h_;
  GradFn gradient_;
  float featureSize_;
  std::string name_;
};

// h = amplitude · sin(2π k u) · sin(2π k v), with its exact gradient.
std::unique_ptr<FunctionHeight> makeSineHeight(double amplitude, double k);

// A W×H grid of texel-centred samples (texel (i, j) at uv = ((i+½)/W, (j+½)/H), row j = 0 at
// the top, v down), bilinearly interpolated with periodic wrap.
class GridHeight final : public HeightField {
 public:
  GridHeight(int width, int height, std::vector<float> values);
  float eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const override;
  float featureSize() const override { return 1.0f / float(width_); }
  const char* describe() const override { return "grid height"; }
  float at(int i, int j) const;  // periodic

 private:
  int width_, height_;
  std::vector<float> values_;
};

// An RGBA image looked up at the nearest texel (periodic), or one constant value.
class GridTexture final : public Texture {
 public:
  GridTexture(int width, int height, std::vector<vec4> texels);
  explicit GridTexture(const vec4& constant) : GridTexture(1, 1, {constant}) {}
  vec4 eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const override;
  bool isConstant() const override { return width_ == 1 && height_ == 1; }

  mutable vec2 lastDuvdx{0}, lastDuvdy{0};

 private:
  int width_, height_;
  std::vector<vec4> texels_;
};

// A Lambertian material whose BSDF remembers the ShadingPoint it was made for, so tests can
// read exactly what a wrapper handed down. {"type": "probe", "emission": c} also emits c.
class ProbeBsdf final : public LocalBsdf {
 public:
  explicit ProbeBsdf(const ShadingPoint& sp) : LocalBsdf(sp.frame), seen(sp) {}
  uint32_t flags() const override { return kReflection | kDiffuse; }
  Color albedo() const override { return Color(1.0f); }
  ShadingPoint seen;

 protected:
  Color evalLocal(const vec3& wo, const vec3& wi) const override;
  float pdfLocal(const vec3& wo, const vec3& wi) const override;
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override;
};

// Serves materials and the in-memory fields/textures above to JsonParams:
//   "height": "<name>" → the height registered under name;
//   a texture {"test_texture": "<name>"} → the texture registered under name;
//   a material {"type": "probe"} → a ProbeBsdf material; any other type → the plugin registry
//   (plugins are loaded from RELIEF_TEST_PLUGIN_DIR first, so the freshly built ones are used).
class TestContext final : public ParamContext {
 public:
  ~TestContext() override;
  const HeightField* addHeight(const std::string& name, std::unique_ptr<HeightField> height);
  const Texture* addTexture(const std::string& name, std::unique_ptr<Texture> texture);
  // Creates the material for spec (a JSON object), owned by this context; throws InputError.
  const Material* create(const nlohmann::json& spec);

  const Texture* constantTexture(const Color& value) override;
  const Texture* texture(const nlohmann::json& spec, bool srgb, const std::string& where) override;
  const HeightField* height(const nlohmann::json& spec, const std::string& where) override;
  const Material* material(const nlohmann::json& spec, const std::string& where) override;

 private:
  std::map<std::string, std::unique_ptr<HeightField>> heights_;
  std::map<std::string, std::unique_ptr<Texture>> textures_;
  std::vector<std::unique_ptr<Texture>> constants_;
  std::vector<std::unique_ptr<Material>> probes_;
  std::vector<MaterialPtr> materials_;
};

// Loads <RELIEF_TEST_PLUGIN_DIR>/<name>.so into the registry (once); false when not built.
bool loadTestPlugin(const std::string& name);

// The shading normal of the BSDF `material` returns at sp (asserts it returned one).
vec3 shadedNormal(const Material& material, const ShadingPoint& sp);
// The probe BSDF behind `material` at sp (the material must wrap a probe); null otherwise.
const ProbeBsdf* probeAt(const Material& material, const ShadingPoint& sp, Arena& arena);

}  // namespace relief::test

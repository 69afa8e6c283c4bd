// Test helpers for the relief wrapper materials: see relief_helpers.h.
#include "support/relief_helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "shared/normal_fixes.h"

namespace relief::test {

using nlohmann::json;

ShadingPoint planePoint(const vec2& uv, float lu, float lv, float footprint) {
  ShadingPoint sp;
  sp.p = vec3(lu * uv.x, lv * uv.y, 0.0f);
  sp.wo = glm::normalize(vec3(0.3f, -0.2f, 1.0f));
  sp.ng = vec3(0, 0, 1);
  sp.n = vec3(0, 0, 1);
  sp.dpdu = vec3(lu, 0, 0);
  sp.dpdv = vec3(0, lv, 0);
  sp.uv = uv;
  sp.hasUV = true;
  if (footprint > 0.0f) {
    sp.hasDifferentials = true;
    sp.dudx = footprint;
    sp.dvdy = footprint;
    sp.dpdx = sp.dpdu * footprint;
    sp.dpdy = sp.dpdv * footprint;
  }
  sp.frontFace = glm::dot(sp.wo, sp.ng) > 0.0f;
  sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
  sp.objectId = 7;
  return sp;
}

double angleDegrees(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / M_PI;
}

bool isFinite(const vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// ---------------------------------------------------------------------------------------
FunctionHeight::FunctionHeight(Fn h, GradFn gradient, float featureSize, std::string name)
    : h_(std::move(h)),
      gradient_(std::move(gradient)),
      featureSize_(featureSize),
      name_(std::move(name)) {}

float FunctionHeight::eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const {
  {
    std::lock_guard<std::mutex> lock(record_);
    lastDuvdx = duvdx;
    lastDuvdy = duvdy;
    evaluatedAt.push_back(uv);
  }
  return float(h_(uv.x, uv.y));
}

bool FunctionHeight::gradient(const vec2& uv, vec2* dhduv) const {
  if (!gradient_) return false;
  *dhduv = vec2(gradient_(uv.x, uv.y));
  return true;
}

bool FunctionHeight::evalWithGradient(const vec2& uv, const vec2& duvdx, const vec2& duvdy,
                                      float* h, vec2* dhduv) const {
  if (!filteredLookup || !gradient_) return false;
  *h = eval(uv, duvdx, duvdy);
  return gradient(uv, dhduv);
}

std::unique_ptr<FunctionHeight> makeSineHeight(double amplitude, double k) {
  const double w = 2.0 * M_PI * k;
  return std::make_unique<FunctionHeight>(
      [=](double u, double v) { return amplitude * std::sin(w * u) * std::sin(w * v); },
      [=](double u, double v) {
        return glm::dvec2(amplitude * w * std::cos(w * u) * std::sin(w * v),
                          amplitude * w * std::sin(w * u) * std::cos(w * v));
      },
      float(0.05 / k), "sines");
}

// ---------------------------------------------------------------------------------------
GridHeight::GridHeight(int width, int height, std::vector<float> values)
    : width_(width), height_(height), values_(std::move(values)) {}

float GridHeight::at(int i, int j) const {
  i = ((i % width_) + width_) % width_;
  j = ((j % height_) + height_) % height_;
  return values_[size_t(j) * width_ + i];
}

float GridHeight::eval(const vec2& uv, const vec2&, const vec2&) const {
  // Bilinear between texel centres, in double so that the interpolation is exact at them.
  const double x = double(uv.x) * width_ - 0.5, y = double(uv.y) * height_ - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const int i = int(fx), j = int(fy);
  const double tx = x - fx, ty = y - fy;
  const double top = (1 - tx) * at(i, j) + tx * at(i + 1, j);
  const double bottom = (1 - tx) * at(i, j + 1) + tx * at(i + 1, j + 1);
  return float((1 - ty) * top + ty * bottom);
}

GridTexture::GridTexture(int width, int height, std::vector<vec4> texels)
    : width_(width), height_(height), texels_(std::move(texels)) {}

vec4 GridTexture::eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const {
  lastDuvdx = duvdx;
  lastDuvdy = duvdy;
  int i = int(std::floor(double(uv.x) * width_)), j = int(std::floor(double(uv.y) * height_));
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) i = j = 0;
  i = ((i % width_) + width_) % width_;
  j = ((j % height_) + height_) % height_;
  return texels_[size_t(j) * width_ + i];
}

// ---------------------------------------------------------------------------------------
Color ProbeBsdf::evalLocal(const vec3& wo, const vec3& wi) const {
  if (wo.z <= 0 || wi.z <= 0) return Color(0);
  return Color(kInvPi * wi.z);
}
float ProbeBsdf::pdfLocal(const vec3& wo, const vec3& wi) const {
  return wo.z <= 0 || wi.z <= 0 ? 0.0f : kInvPi * wi.z;
}
bool ProbeBsdf::sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const {
  if (wo.z <= 0) return false;
  const float r = std::sqrt(u.y), phi = 2.0f * kPi * u.z;
  out->wi = vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u.y)));
  out->pdf = kInvPi * out->wi.z;
  out->weight = Color(1.0f);
  out->lobe = kReflection | kDiffuse;
  return out->pdf > 0;
}

namespace {

class ProbeMaterial final : public Material {
 public:
  explicit ProbeMaterial(const Color& emission) : emission_(emission) {}
  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    return arena.make<ProbeBsdf>(sp);
  }
  Color emission(const ShadingPoint& sp) const override { return emission_; }
  bool isEmissive() const override { return emission_ != Color(0); }
  Color averageEmission() const override { return emission_; }

 private:
  Color emission_;
};

}  // namespace

TestContext::~TestContext() {
  // Wrappers point at what they wrap: destroy the outermost (newest) first.
  while (!materials_.empty()) materials_.pop_back();
}

const HeightField* TestContext::addHeight(const std::string& name,
                                          std::unique_ptr<HeightField> height) {
  return (heights_[name] = std::move(height)).get();
}

const Texture* TestContext::addTexture(const std::string& name, std::unique_ptr<Texture> texture) {
  return (textures_[name] = std::move(texture)).get();
}

const Material* TestContext::create(const json& spec) {
  return material(spec, "test material");
}

const Texture* TestContext::constantTexture(const Color& value) {
  constants_.push_back(std::make_unique<GridTexture>(vec4(value, 1.0f)));
  return constants_.back().get();
}

const Texture* TestContext::texture(const json& spec, bool, const std::string& where) {
  if (spec.contains("test_texture") && spec["test_texture"].is_string()) {
    auto it = textures_.find(spec["test_texture"].get<std::string>());
    if (it != textures_.end()) return it->second.get();
  }
  throw InputError(where + ": no test texture " + spec.dump());
}

const HeightField* TestContext::height(const json& spec, const std::string& where) {
  if (spec.is_string()) {
    auto it = heights_.find(spec.get<std::string>());
    if (it != heights_.end()) return it->second.get();
  }
  throw InputError(where + ": no test height " + spec.dump());
}

const Material* TestContext::material(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("type") || !spec["type"].is_string())
    throw InputError(where + ": a material needs a \"type\", got " + spec.dump());
  const std::string type = spec["type"].get<std::string>();
  if (type == "probe") {
    const Color emission =
        spec.contains("emission") ? parseColor(spec["emission"], where) : Color(0);
    probes_.push_back(std::make_unique<ProbeMaterial>(emission));
    return probes_.back().get();
  }
  loadTestPlugin(type);
  JsonParams params(spec, where, *this);
  materials_.push_back(PluginRegistry::instance().create(type, params));
  for (const auto& key : params.unusedKeys())
    ADD_FAILURE() << where << ": plugin '" << type << "' ignored the key '" << key << "'";
  return materials_.back().get();
}

bool loadTestPlugin(const std::string& name) {
  static std::map<std::string, bool> loaded;
  auto it = loaded.find(name);
  if (it != loaded.end()) return it->second;
  const std::string path = std::string(RELIEF_TEST_PLUGIN_DIR) + "/" + name + ".so";
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (exists) PluginRegistry::instance().loadFile(path);
  return loaded[name] = exists;
}

vec3 shadedNormal(const Material& material, const ShadingPoint& sp) {
  Arena arena;
  const Bsdf* bsdf = material.bsdf(sp, arena);
  EXPECT_NE(bsdf, nullptr);
  return bsdf ? bsdf->shadingNormal() : vec3(NAN);
}

const ProbeBsdf* probeAt(const Material& material, const ShadingPoint& sp, Arena& arena) {
  const Bsdf* bsdf = material.bsdf(sp, arena);
  // The relief fixes (leak_guard, terminator) may wrap the probe: look through.
  if (const auto* fixed = dynamic_cast<const normalfix::ClassicFixBsdf*>(bsdf))
    bsdf = &fixed->base();
  return dynamic_cast<const ProbeBsdf*>(bsdf);
}

}  // namespace relief::test

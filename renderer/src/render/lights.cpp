#include "render/lights.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "core/error.h"

namespace relief {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The cosine between a surface's normal n and the unit direction wi, clamped at 0; 1 when
// there is no surface (n zero).
float facing(const glm::vec3& n, const glm::vec3& wi) {
  return n == glm::vec3(0.0f) ? 1.0f : std::max(0.0f, glm::dot(n, wi));
}

class PointLight final : public Light {
 public:
  PointLight(const glm::vec3& p, const Color& intensity) : p_(p), intensity_(intensity) {}
  bool sample(const glm::vec3& p, const glm::vec2&, LightSample* s) const override {
    const glm::vec3 d = p_ - p;
    const float d2 = glm::dot(d, d);
    if (!(d2 > 0)) return false;
    s->dist = std::sqrt(d2);
    s->wi = d / s->dist;
    s->L = intensity_ / d2;
    s->pdf = 1;
    s->delta = true;
    return true;
  }
  float pdf(const glm::vec3&, const glm::vec3&, float, const glm::vec3&) const override {
    return 0;
  }
  float power() const override { return 4 * kPi * luminance(intensity_); }
  float irradianceFrom(const glm::vec3& p, const glm::vec3& n) const override {
    const glm::vec3 d = p_ - p;
    const float d2 = glm::dot(d, d);
    if (!(d2 > 0)) return 0;
    return luminance(intensity_) / d2 * facing(n, d / std::sqrt(d2));
  }
  bool isDelta() const override { return true; }

 private:
  glm::vec3 p_;
  Color intensity_;
};

class DirectionalLight final : public Light {
 public:
  DirectionalLight(const glm::vec3& dir, const Color& irradiance, float sceneRadius)
      : toLight_(-glm::normalize(dir)), irradiance_(irradiance), sceneRadius_(sceneRadius) {}
  bool sample(const glm::vec3&, const glm::vec2&, LightSample* s) const override {
    s->wi = toLight_;
    s->dist = kInf;
    s->L = irradiance_;
    s->pdf = 1;
    s->delta = true;
    return true;
  }
  float pdf(const glm::vec3&, const glm::vec3&, float, const glm::vec3&) const override {
    return 0;
  }
  float power() const override {
    return kPi * sceneRadius_ * sceneRadius_ * luminance(irradiance_);
  }
  float irradianceFrom(const glm::vec3&, const glm::vec3& n) const override {
    return luminance(irradiance_) * facing(n, toLight_);
  }
  bool isDelta() const override { return true; }

 private:
  glm::vec3 toLight_;
  Color irradiance_;
  float sceneRadius_;
};

// Samples the cone of directions the sphere subtends (uniform in solid angle).
class SphereLight final : public Light {
 public:
  SphereLight(const glm::vec3& c, float r, const Color& radiance)
      : c_(c), r_(r), radiance_(radiance) {}
  bool sample(const glm::vec3& p, const glm::vec2& u, LightSample* s) const override {
    const glm::vec3 toC = c_ - p;
    const float d2 = glm::dot(toC, toC);
    if (d2 <= r_ * r_ * 1.0001f) return false;  // inside: the light is everywhere, skip NEE
    const float d = std::sqrt(d2);
    const float sin2Max = r_ * r_ / d2;
    const float cosMax = std::sqrt(std::max(0.0f, 1 - sin2Max));
    const float cosT = 1 - u.x * (1 - cosMax);
    const float sinT = std::sqrt(std::max(0.0f, 1 - cosT * cosT));
    const float phi = 2 * kPi * u.y;
    const Frame f = Frame::fromNormal(toC / d);
    s->wi = f.toWorld(glm::vec3(std::cos(phi) * sinT, std::sin(phi) * sinT, cosT));
    // Distance to the sphere along wi (nearest root).
    const float b = glm::dot(s->wi, toC);
    const float disc = std::max(0.0f, b * b - (d2 - r_ * r_));
    s->dist = b - std::sqrt(disc);
    s->L = radiance_;
    s->pdf = 1.0f / (2 * kPi * (1 - cosMax));
    s->delta = false;
    return std::isfinite(s->pdf);
  }
  float pdf(const glm::vec3& p, const glm::vec3&, float, const glm::vec3&) const override {
    const glm::vec3 toC = c_ - p;
    const float d2 = glm::dot(toC, toC);
    if (d2 <= r_ * r_ * 1.0001f) return 0;
    const float cosMax = std::sqrt(std::max(0.0f, 1 - r_ * r_ / d2));
    return 1.0f / (2 * kPi * (1 - cosMax));
  }
  float power() const override { return kPi * 4 * kPi * r_ * r_ * luminance(radiance_); }
  // A sphere of radiance L subtending sin²θ = r²/d² gives π L sin²θ facing it.
  float irradianceFrom(const glm::vec3& p, const glm::vec3& n) const override {
    const glm::vec3 toC = c_ - p;
    const float d2 = glm::dot(toC, toC);
    if (d2 <= r_ * r_ * 1.0001f) return 0;  // inside: not sampled (see sample)
    return kPi * luminance(radiance_) * (r_ * r_ / d2) * facing(n, toC / std::sqrt(d2));
  }

 private:
  glm::vec3 c_;
  float r_;
  Color radiance_;
};

// An emissive triangle mesh (world space): triangles chosen by area, points uniform.
class MeshLight final : public Light {
 public:
  MeshLight(const GeometryRecord& rec, const Material* material) : material_(material) {
    const Mesh& m = *rec.mesh;
    std::vector<float> areas;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
      Tri tri;
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = m.indices[3 * t + k];
        tri.p[k] =
            rec.instanced ? glm::vec3(rec.toWorld * glm::vec4(m.positions[i], 1)) : m.positions[i];
        tri.uv[k] = m.uvs.empty() ? glm::vec2(0) : m.uvs[i];
        tri.uv1[k] = m.uvs1.empty() ? tri.uv[k] : m.uvs1[i];
        tri.color[k] = m.colors.empty() ? glm::vec4(1) : m.colors[i];
        tri.n[k] =
            m.normals.empty()
                ? glm::vec3(0)
                : glm::normalize(rec.instanced ? rec.normalToWorld * m.normals[i] : m.normals[i]);
      }
      const glm::vec3 c = glm::cross(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]);
      const float a = 0.5f * glm::length(c);
      tri.ng = a > 0 ? c / (2 * a) : glm::vec3(0, 0, 1);
      if (!m.normals.empty() && glm::dot(tri.ng, tri.n[0] + tri.n[1] + tri.n[2]) < 0)
        tri.ng = -tri.ng;
      tris_.push_back(tri);
      areas.push_back(a);
      area_ += a;
    }
    dist_ = Distribution1D(areas);
    radiance_ = luminance(material->averageEmission());
  }
  bool sample(const glm::vec3& p, const glm::vec2& u, LightSample* s) const override {
    if (!(area_ > 0)) return false;
    float pmf, ux;
    const size_t t = dist_.sampleDiscrete(u.x, &pmf, &ux);
    const Tri& tri = tris_[t];
    const float su = std::sqrt(ux);
    const float b0 = 1 - su, b1 = u.y * su, b2 = 1 - b0 - b1;
    const glm::vec3 q = tri.p[0] * b0 + tri.p[1] * b1 + tri.p[2] * b2;
    glm::vec3 d = q - p;
    const float d2 = glm::dot(d, d);
    if (!(d2 > 0)) return false;
    s->dist = std::sqrt(d2);
    s->wi = d / s->dist;
    const float cosL = std::abs(glm::dot(tri.ng, s->wi));
    if (cosL < 1e-7f) return false;
    ShadingPoint sp;
    sp.p = q;
    sp.ng = sp.n = tri.ng;
    sp.wo = -s->wi;
    sp.uv = tri.uv[0] * b0 + tri.uv[1] * b1 + tri.uv[2] * b2;
    sp.hasUV = true;
    sp.uv1 = tri.uv1[0] * b0 + tri.uv1[1] * b1 + tri.uv1[2] * b2;
    sp.color = tri.color[0] * b0 + tri.color[1] * b1 + tri.color[2] * b2;
    sp.frontFace = glm::dot(sp.wo, tri.ng) > 0;
    sp.frame = Frame::fromNormal(tri.ng);
    s->L = material_->emission(sp);
    s->pdf = d2 / (cosL * area_);  // uniform over the whole area: pmf·(1/area_t) = 1/area
    s->delta = false;
    return true;
  }
  float pdf(const glm::vec3&, const glm::vec3& wi, float t,
            const glm::vec3& nLight) const override {
    const float cosL = std::abs(glm::dot(nLight, wi));
    if (cosL < 1e-7f || !(area_ > 0)) return 0;
    return t * t / (cosL * area_);
  }
  float power() const override { return kPi * area_ * radiance_; }

 private:
  struct Tri {
    glm::vec3 p[3], n[3];
    glm::vec2 uv[3], uv1[3];
    glm::vec4 color[3];
    glm::vec3 ng;
  };
  std::vector<Tri> tris_;
  Distribution1D dist_;
  float area_ = 0, radiance_ = 0;
  const Material* material_;
};

// Constant or lat-long environment. Lat-long as a panorama viewer shows it from inside:
// v = θ/π from +Y (top row up), u = φ/2π with φ from +Z toward −X, so that facing −Z (u =
// 0.5) with +Y up, u grows to the right (+X); then turned by `rotation` about +Y
// (right-handed). Importance sampled by luminance·sinθ.
class EnvironmentLight final : public Light {
 public:
  EnvironmentLight(const LightDesc& d, float sceneRadius)
      : scale_(d.color), sceneRadius_(sceneRadius) {
    rotation_ = glm::radians(d.rotationDeg);
    if (d.file.empty()) {
      avg_ = luminance(scale_);
      return;
    }
    OIIO::ImageBuf img(d.file);
    if (!img.read(0, 0, true, OIIO::TypeDesc::FLOAT))
      throw InputError(d.file + ": cannot read environment map: " + img.geterror());
    const auto& spec = img.spec();
    w_ = spec.width;
    h_ = spec.height;
    if (w_ < 1 || h_ < 1) throw InputError(d.file + ": environment map is empty");
    const int nc = spec.nchannels;
    pixels_.resize(size_t(w_) * h_);
    std::vector<float> buf(size_t(w_) * h_ * nc);
    img.get_pixels(OIIO::ROI(0, w_, 0, h_, 0, 1, 0, nc), OIIO::TypeDesc::FLOAT, buf.data());
    std::vector<float> weights(pixels_.size());
    double sum = 0;
    for (int y = 0; y < h_; ++y) {
      const float sinT = std::sin(kPi * (y + 0.5f) / h_);
      for (int x = 0; x < w_; ++x) {
        const float* px = &buf[(size_t(y) * w_ + x) * nc];
        Color c = nc >= 3 ? Color(px[0], px[1], px[2]) : Color(px[0]);
        if (!std::isfinite(c.x + c.y + c.z)) {
          throw InputError(d.file + ": environment map has NaN/Inf at pixel (" + std::to_string(x) +
                           ", " + std::to_string(y) + ")");
        }
        c = glm::max(c, Color(0)) * scale_;
        pixels_[size_t(y) * w_ + x] = c;
        weights[size_t(y) * w_ + x] = luminance(c) * sinT;
        sum += luminance(c) * sinT;
      }
    }
    avg_ = float(sum / (double(w_) * h_) * kPi / 2);  // ≈ mean luminance over the sphere
    dist_ = Distribution2D(weights, w_, h_);
  }

  Color escaped(const glm::vec3& d) const override {
    if (pixels_.empty()) return scale_;
    const glm::vec2 uv = toUv(d);
    const int x = std::min(int(uv.x * w_), w_ - 1), y = std::min(int(uv.y * h_), h_ - 1);
    return pixels_[size_t(y) * w_ + x];
  }
  bool sample(const glm::vec3&, const glm::vec2& u, LightSample* s) const override {
    s->dist = kInf;
    s->delta = false;
    if (pixels_.empty()) {  // uniform sphere
      const float z = 1 - 2 * u.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y;
      s->wi = glm::vec3(r * std::cos(phi), z, r * std::sin(phi));
      s->pdf = 1 / (4 * kPi);
      s->L = scale_;
      return true;
    }
    float pdfUv;
    const glm::vec2 uv = dist_.sample(u, &pdfUv);
    const float theta = uv.y * kPi, sinT = std::sin(theta);
    if (!(pdfUv > 0) || sinT <= 0) return false;
    s->wi = fromUv(uv);
    s->pdf = pdfUv / (2 * kPi * kPi * sinT);
    s->L = escaped(s->wi);
    return true;
  }
  // A constant sky seen from a surface: mostly cosine-weighted about n (the part of the sky
  // the surface sees, weighted as a diffuse surface weights it), with kUniformShare of the
  // samples uniform over the sphere so that every direction (transmission, glossy lobes
  // below the normal) keeps a pdf. A map: its own importance, n unused.
  static constexpr float kUniformShare = 0.25f;
  bool sampleFrom(const glm::vec3& p, const glm::vec3& n, const glm::vec2& u,
                  LightSample* s) const override {
    if (!pixels_.empty() || n == glm::vec3(0.0f)) return sample(p, u, s);
    if (u.x < kUniformShare) {
      if (!sample(p, glm::vec2(u.x / kUniformShare, u.y), s)) return false;
    } else {
      const glm::vec2 v((u.x - kUniformShare) / (1 - kUniformShare), u.y);
      const float r = std::sqrt(v.x), phi = 2 * kPi * v.y;
      const Frame f = Frame::fromNormal(n);
      s->wi = f.toWorld(
          glm::vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - v.x))));
      s->dist = kInf;
      s->delta = false;
      s->L = scale_;
    }
    s->pdf = pdfFrom(p, n, s->wi, 0, glm::vec3(0));
    return s->pdf > 0;
  }
  float pdfFrom(const glm::vec3& p, const glm::vec3& n, const glm::vec3& wi, float t,
                const glm::vec3& nLight) const override {
    if (!pixels_.empty() || n == glm::vec3(0.0f)) return pdf(p, wi, t, nLight);
    const float cosTheta = std::max(0.0f, glm::dot(n, wi) / glm::length(wi));
    return kUniformShare / (4 * kPi) + (1 - kUniformShare) * cosTheta * kInvPi;
  }
  float pdf(const glm::vec3&, const glm::vec3& wi, float, const glm::vec3&) const override {
    if (pixels_.empty()) return 1 / (4 * kPi);
    const glm::vec2 uv = toUv(wi);
    // sinθ straight from the direction: sin(acos(y)) loses digits near the poles, where it
    // disagreed with the pdf sample() had returned, even gave 0 for a sampled direction.
    const float sinT = std::sqrt(wi.x * wi.x + wi.z * wi.z) / glm::length(wi);
    if (!(sinT > 0)) return 0;
    return dist_.pdf(uv) / (2 * kPi * kPi * sinT);
  }
  float power() const override { return 4 * kPi * kPi * sceneRadius_ * sceneRadius_ * avg_; }
  // A sky of mean luminance L over the hemisphere a surface sees gives it π L.
  float irradianceFrom(const glm::vec3&, const glm::vec3&) const override {
    return kPi * (pixels_.empty() ? luminance(scale_) : avg_);
  }
  bool isEnvironment() const override { return true; }

 private:
  // atan2(x, z) is the right-handed angle about +Y from +Z; the map's φ runs the other way.
  glm::vec2 toUv(const glm::vec3& d) const {
    float phi = rotation_ - std::atan2(d.x, d.z);
    phi -= 2 * kPi * std::floor(phi / (2 * kPi));
    const float theta = std::atan2(std::sqrt(d.x * d.x + d.z * d.z), d.y);  // exact near poles
    return {glm::clamp(phi / (2 * kPi), 0.0f, 0x1.fffffep-1f),
            glm::clamp(theta / kPi, 0.0f, 0x1.fffffep-1f)};
  }
  glm::vec3 fromUv(const glm::vec2& uv) const {
    const float angle = rotation_ - uv.x * 2 * kPi, theta = uv.y * kPi;
    return {std::sin(theta) * std::sin(angle), std::cos(theta), std::sin(theta) * std::cos(angle)};
  }
  Color scale_;
  float sceneRadius_, rotation_ = 0, avg_ = 0;
  int w_ = 0, h_ = 0;
  std::vector<Color> pixels_;
  Distribution2D dist_;
};

float sceneRadiusOf(const SceneGeometry& g) {
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const auto& r : g.records()) {
    if (r.kind != GeometryRecord::Kind::Triangles) continue;
    for (const auto& p : r.mesh->positions) {
      const glm::vec3 w = r.instanced ? glm::vec3(r.toWorld * glm::vec4(p, 1)) : p;
      lo = glm::min(lo, w);
      hi = glm::max(hi, w);
    }
  }
  return lo.x <= hi.x ? std::max(0.5f * glm::length(hi - lo), 1e-3f) : 1.0f;
}

}  // namespace

LightSet::~LightSet() = default;

LightSet::LightSet(const Scene& scene, SceneGeometry& geometry) {
  const float radius = sceneRadiusOf(geometry);
  for (const auto& d : scene.lights) {
    switch (d.type) {
      case LightType::Point:
        lights_.push_back(std::make_unique<PointLight>(d.position, d.color));
        break;
      case LightType::Directional:
        lights_.push_back(std::make_unique<DirectionalLight>(d.direction, d.color, radius));
        break;
      case LightType::Sphere:
        lights_.push_back(std::make_unique<SphereLight>(d.position, d.radius, d.color));
        geometry.addSphere(d.position, d.radius, d.color, int(lights_.size() - 1));
        break;
      case LightType::Environment:
        if (environment_) throw InputError(scene.path + ": more than one environment light");
        lights_.push_back(std::make_unique<EnvironmentLight>(d, radius));
        environment_ = lights_.back().get();
        environmentIndex_ = int(lights_.size() - 1);
        break;
    }
  }
  for (auto& rec : geometry.records()) {
    if (rec.kind != GeometryRecord::Kind::Triangles || rec.material < 0) continue;
    const Material* m = scene.materials[rec.material].shaded;
    if (!m || !m->isEmissive()) continue;
    lights_.push_back(std::make_unique<MeshLight>(rec, m));
    rec.light = int(lights_.size() - 1);
  }
  std::vector<float> powers;
  for (const auto& l : lights_) powers.push_back(std::max(l->power(), 0.0f));
  if (!lights_.empty()) select_ = Distribution1D(powers);
  byContribution_ = !lights_.empty() && lights_.size() <= kMaxChosenByContribution;
  for (const auto& l : lights_)
    if (l->irradianceFrom(glm::vec3(0.0f), glm::vec3(0.0f)) < 0) byContribution_ = false;
}

bool LightSet::contributions(const glm::vec3& p, const glm::vec3& n, float* w) const {
  if (!byContribution_) return false;
  float sum = 0;
  for (size_t i = 0; i < lights_.size(); ++i) {
    const float e = lights_[i]->irradianceFrom(p, n);
    w[i] = std::isfinite(e) && e > 0 ? e : 0.0f;
    sum += w[i];
  }
  if (!(sum > 0) || !std::isfinite(sum)) return false;  // nothing reaches it: by power
  for (size_t i = 0; i < lights_.size(); ++i) w[i] /= sum;
  return true;
}

const Light* LightSet::choose(float u, float* pmf, size_t* index) const {
  if (lights_.empty()) return nullptr;
  const size_t i = select_.sampleDiscrete(u, pmf);
  if (index) *index = i;
  return lights_[i].get();
}

float LightSet::mixture(size_t i, const float* w) const {
  return kPowerShare * select_.discretePmf(i) + (1 - kPowerShare) * w[i];
}

const Light* LightSet::chooseFrom(const glm::vec3& p, const glm::vec3& n, float u, float* pmf,
                                  size_t* index) const {
  float w[kMaxChosenByContribution];
  if (!contributions(p, n, w)) return choose(u, pmf, index);  // by power alone
  // One cdf over the mixture, so that each light takes one interval of u (stratified by the
  // sampler as a whole, where two intervals per light would not be).
  size_t i = 0;
  float q = mixture(0, w), cdf = q;
  while (i + 1 < lights_.size() && !(u < cdf)) {
    ++i;
    q = mixture(i, w);
    cdf += q;
  }
  // Round-off at the top of the cdf: never a light of probability 0.
  while (!(q > 0) && i > 0) {
    --i;
    q = mixture(i, w);
  }
  if (index) *index = i;
  *pmf = q;
  return lights_[i].get();
}

float LightSet::pmfFrom(const glm::vec3& p, const glm::vec3& n, size_t index) const {
  float w[kMaxChosenByContribution];
  if (!contributions(p, n, w)) return select_.discretePmf(index);
  return mixture(index, w);
}

}  // namespace relief

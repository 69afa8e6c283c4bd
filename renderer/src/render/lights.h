// Lights: point, directional, sphere, emissive meshes (quad lights are meshes), and
// constant or lat-long environment. Each can be sampled from a point and report the pdf
// of a direction, for next-event estimation with multiple importance sampling.
#pragma once
#include <relief/plugin.h>

#include <memory>
#include <vector>

#include "core/distribution.h"
#include "geometry/scene_geometry.h"
#include "scene/scene.h"

namespace relief {

struct LightSample {
  glm::vec3 wi{0};  // toward the light
  float dist = 0;   // to the sampled point (infinity for distant lights)
  Color L{0};       // radiance arriving (for delta lights: intensity / d² or irradiance)
  float pdf = 0;    // solid angle (1 for delta lights)
  bool delta = false;
};

class Light {
 public:
  virtual ~Light() = default;
  virtual bool sample(const glm::vec3& p, const glm::vec2& u, LightSample* out) const = 0;
  // Solid-angle pdf of sampling direction wi from p that reached the light at distance t
  // on a surface with normal nLight (ignored by lights that do not need them).
  virtual float pdf(const glm::vec3& p, const glm::vec3& wi, float t,
                    const glm::vec3& nLight) const = 0;
  // The same, from a surface point whose geometric normal, turned toward the viewer's side, is
  // n (zero when there is no surface): lights that can sample better knowing the surface
  // override both; the default ignores n. Integrators that pass n to one pass it to the other.
  virtual bool sampleFrom(const glm::vec3& p, const glm::vec3& n, const glm::vec2& u,
                          LightSample* out) const {
    return sample(p, u, out);
  }
  virtual float pdfFrom(const glm::vec3& p, const glm::vec3& n, const glm::vec3& wi, float t,
                        const glm::vec3& nLight) const {
    return pdf(p, wi, t, nLight);
  }
  virtual float power() const = 0;  // a luminance-like weight for choosing lights
  // Roughly the irradiance (luminance) the light gives at p on a surface facing n (zero n: no
  // surface, facing the light), occlusion ignored: for choosing lights by what they
  // contribute at a point. Negative when the light cannot tell (emissive meshes).
  virtual float irradianceFrom(const glm::vec3& /*p*/, const glm::vec3& /*n*/) const {
    return -1.0f;
  }
  virtual bool isDelta() const { return false; }
  virtual bool isEnvironment() const { return false; }
  // Radiance of a ray escaping along d (environment only).
  virtual Color escaped(const glm::vec3& d) const { return Color(0); }
};

class LightSet {
 public:
  // Builds lights from the scene's descriptions and its emissive geometry, and adds the
  // visible sphere-light records to `geometry` (before the accelerator is built).
  LightSet(const Scene& scene, SceneGeometry& geometry);
  ~LightSet();

  size_t size() const { return lights_.size(); }
  const Light& light(size_t i) const { return *lights_[i]; }
  // Picks a light by power.
  const Light* choose(float u, float* pmf, size_t* index = nullptr) const;
  float pmf(size_t index) const { return select_.discretePmf(index); }
  // Picks a light by what it contributes at p on a surface facing n (Light::irradianceFrom),
  // with kPowerShare of the choices by power so that no light is ever left out (the estimates
  // can be 0 where a light still gives some: a sphere light whose centre is below the horizon
  // but part of it above, shading normals tilted past the geometric one); by power alone when
  // a light cannot estimate its contribution or there are more than kMaxChosenByContribution.
  // Surfaces that transmit pass n = 0: every light counts as facing them.
  // pmfFrom is the probability chooseFrom gives `index` at the same p and n.
  static constexpr float kPowerShare = 0.1f;
  static constexpr size_t kMaxChosenByContribution = 8;
  const Light* chooseFrom(const glm::vec3& p, const glm::vec3& n, float u, float* pmf,
                          size_t* index = nullptr) const;
  float pmfFrom(const glm::vec3& p, const glm::vec3& n, size_t index) const;
  // With at most kSampleEveryLight lights, next-event estimation samples each of them at every
  // vertex (one shadow ray per light) instead of choosing one: a sunlit surface under a sky
  // then has no noise from the choice (which at 1 spp is most of its noise). Cycles' direct
  // light has none there either.
  static constexpr size_t kSampleEveryLight = 4;
  bool samplesEveryLight() const { return lights_.size() <= kSampleEveryLight; }
  // The probability that next-event estimation at p, facing n, samples light `index`: 1 when
  // every light is sampled, else pmfFrom. For the MIS weights of BSDF-sampled hits.
  float nextEventPmf(const glm::vec3& p, const glm::vec3& n, size_t index) const {
    return samplesEveryLight() ? 1.0f : pmfFrom(p, n, index);
  }
  const Light* environment() const { return environment_; }
  int environmentIndex() const { return environmentIndex_; }
  Color escaped(const glm::vec3& d) const {
    return environment_ ? environment_->escaped(d) : Color(0);
  }

 private:
  // Each light's irradiance at p over their sum, into w; false when choosing by power.
  bool contributions(const glm::vec3& p, const glm::vec3& n, float* w) const;
  // Light i's probability in the mixture of power and contributions w.
  float mixture(size_t i, const float* w) const;

  std::vector<std::unique_ptr<Light>> lights_;
  Distribution1D select_;
  bool byContribution_ = false;  // every light estimates its contribution, and few lights
  const Light* environment_ = nullptr;
  int environmentIndex_ = -1;
};

inline float luminance(const Color& c) {
  return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

}  // namespace relief

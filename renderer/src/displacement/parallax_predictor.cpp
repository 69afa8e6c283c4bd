#include "displacement/parallax_predictor.h"

#include <algorithm>
#include <cmath>

namespace relief {

ParallaxPredictor::ParallaxPredictor(const FilmProjection& camera, float heightRange,
                                     const std::vector<LightDesc>& lights)
    : camera_(camera), heightRange_(std::max(heightRange, 0.0f)) {
  for (const LightDesc& light : lights) {
    if (light.type == LightType::Environment) continue;
    Caster c;
    c.directional = light.type == LightType::Directional;
    // LightDesc::direction is the way the light travels.
    c.where = c.directional ? -glm::normalize(light.direction) : light.position;
    casters_.push_back(c);
  }
}

bool ParallaxPredictor::framed(const glm::vec3& p) const {
  glm::vec2 f;
  if (!camera_.project(p, &f)) return false;
  const float w = float(camera_.width()), h = float(camera_.height());
  return f.x >= -0.1f * w && f.x <= 1.1f * w && f.y >= -0.1f * h && f.y <= 1.1f * h;
}

// The largest tan θl · |t − (t·v) v| over the lights (the shadow term without Δh / (d·spread)).
float ParallaxPredictor::shadowSlope(const glm::vec3& p, const glm::vec3& n,
                                     const glm::vec3& v) const {
  if (glm::dot(n, v) <= 0) return 0;  // the camera sees the back: no shadow on it shows
  float most = 0;
  for (const Caster& c : casters_) {
    const glm::vec3 l = c.directional ? c.where : glm::normalize(c.where - p);
    const float cosLight = glm::dot(n, l);
    if (!(cosLight > 0)) continue;
    const glm::vec3 along = l - cosLight * n;  // the shadow falls the other way, same length
    const float sinLight = glm::length(along);
    if (!(sinLight > 1e-6f)) continue;
    const float slope = std::min(sinLight / cosLight, kMaxShadowSlope);
    const float tv = glm::dot(along / sinLight, v);
    most = std::max(most, slope * std::sqrt(std::max(0.0f, 1 - tv * tv)));
  }
  return most;
}

float ParallaxPredictor::pixelsPerHeight(const glm::vec3& p, const glm::vec3& n) const {
  if (!framed(p)) return 0;
  const glm::vec3 toEye = camera_.position() - p;
  const float d = glm::length(toEye);
  if (!(d > 0)) return 0;
  const glm::vec3 v = toEye / d;
  const float sinView = glm::length(glm::cross(n, v));
  return std::max(sinView, shadowSlope(p, n, v)) / (d * camera_.pixelSpread());
}

}  // namespace relief

// Integrators estimate the radiance along one camera ray. Two are provided:
//  * whitted: direct light from every light with shadow rays, perfect specular chains
//    (mirror reflection and refraction) to a depth limit; no indirect diffuse light.
//  * path: unidirectional path tracing with next-event estimation, multiple importance
//    sampling (power heuristic) and Russian roulette.
#pragma once
#include <memory>
#include <string>

#include "accel/embree_accel.h"
#include "core/ray.h"
#include "core/sampler.h"
#include "geometry/scene_geometry.h"
#include "render/film.h"
#include "render/lights.h"
#include "scene/scene.h"

namespace relief {

struct RenderContext {
  const Scene& scene;
  const SceneGeometry& geometry;
  const EmbreeAccel& accel;
  const LightSet& lights;
  float pixelSpread = 0;  // camera radians per pixel, for ray cones
};

struct RayCounts {
  uint64_t camera = 0, shadow = 0, bounce = 0;
  uint64_t nonFinite = 0;  // samples whose radiance was NaN/Inf (dropped)
  uint64_t total() const { return camera + shadow + bounce; }
};

class Integrator {
 public:
  explicit Integrator(const RenderContext& ctx) : ctx_(ctx) {}
  virtual ~Integrator() = default;
  virtual RadianceSample Li(const Ray& cameraRay, Sampler& sampler, Arena& arena,
                            RayCounts& counts) const = 0;

 protected:
  // Closest hit plus the shading point, the material and its BSDF (null for emitters that
  // do not scatter). Returns false when the ray escapes.
  struct SurfaceInfo {
    Hit hit;
    ShadingPoint sp;
    const GeometryRecord* record = nullptr;
    const Material* material = nullptr;
    const Bsdf* bsdf = nullptr;
  };
  // `kind`: the camera ray (depth 0) culls single-sided back faces (EmbreeAccel::intersect).
  bool trace(const Ray& ray, Arena& arena, SurfaceInfo* out,
             RayKind kind = RayKind::Secondary) const;
  // Radiance emitted at the hit toward the ray's origin.
  Color emitted(const SurfaceInfo& s) const;
  // The ray leaving the surface along wi, with a cone that has grown by `extraSpread`.
  Ray spawn(const SurfaceInfo& s, const Ray& in, const glm::vec3& wi, float extraSpread) const;
  // Is the light at `dist` along wi unoccluded from the surface? Shadow rays leave from the
  // smooth-surface point when the scene asks for Hanika's terminator fix.
  bool visible(const SurfaceInfo& s, const glm::vec3& wi, float dist, RayCounts& counts) const;
  // Coverage, depth, normal and albedo AOVs from the camera ray's hit.
  static void recordFirstHit(const SurfaceInfo& s, RadianceSample* out);
  // A radiance that is NaN or infinite becomes 0, counted so failures stay visible in --stats.
  static void dropNonFinite(RadianceSample* out, RayCounts& counts);

  const RenderContext& ctx_;
};

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, const RenderContext& ctx);

inline bool isBlack(const Color& c) {
  return c.x <= 0 && c.y <= 0 && c.z <= 0;
}
inline bool isFinite(const Color& c) {
  return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z);
}
inline float powerHeuristic(float a, float b) {
  const float a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

}  // namespace relief

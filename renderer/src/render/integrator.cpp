#include "render/integrator.h"

#include "core/offset_ray.h"

namespace relief {

std::unique_ptr<Integrator> makeWhittedIntegrator(const RenderContext& ctx);
std::unique_ptr<Integrator> makePathIntegrator(const RenderContext& ctx);

std::unique_ptr<Integrator> makeIntegrator(const std::string& name, const RenderContext& ctx) {
  if (name == "whitted") return makeWhittedIntegrator(ctx);
  return makePathIntegrator(ctx);
}

bool Integrator::trace(const Ray& ray, Arena& arena, SurfaceInfo* out, RayKind kind) const {
  if (!ctx_.accel.intersect(ray, &out->hit, kind)) return false;
  ctx_.geometry.shadingPoint(out->hit, ray, &out->sp);
  out->record = &ctx_.geometry.records()[out->hit.record];
  out->material = nullptr;
  out->bsdf = nullptr;
  if (out->record->material >= 0) {
    out->material = ctx_.scene.materials[out->record->material].shaded;
    out->bsdf = out->material->bsdf(out->sp, arena);
  }
  return true;
}

Color Integrator::emitted(const SurfaceInfo& s) const {
  if (s.record->kind == GeometryRecord::Kind::Sphere)
    return s.sp.frontFace ? s.record->radiance : Color(0);
  if (s.material && s.material->isEmissive()) return s.material->emission(s.sp);
  return Color(0);
}

Ray Integrator::spawn(const SurfaceInfo& s, const Ray& in, const glm::vec3& wi,
                      float extraSpread) const {
  Ray r;
  r.o = spawnOrigin(s.sp.p, s.sp.ng, wi);
  r.d = wi;
  r.hasDifferentials = false;
  r.hasCone = true;
  r.coneWidth = (in.hasCone ? in.coneWidth + in.coneSpread * s.hit.t : 0.0f);
  r.coneSpread = (in.hasCone ? in.coneSpread : ctx_.pixelSpread) + extraSpread;
  return r;
}

void Integrator::recordFirstHit(const SurfaceInfo& s, RadianceSample* out) {
  out->alpha = 1;
  out->depth = s.hit.t;
  out->normal = s.bsdf ? s.bsdf->shadingNormal() : s.sp.n;
  out->albedo = s.bsdf ? s.bsdf->albedo() : Color(0);
}

void Integrator::dropNonFinite(RadianceSample* out, RayCounts& counts) {
  if (isFinite(out->L)) return;
  ++counts.nonFinite;
  out->L = Color(0);
}

bool Integrator::visible(const SurfaceInfo& s, const glm::vec3& wi, float dist,
                         RayCounts& counts) const {
  ++counts.shadow;
  const ShadingPoint& sp = s.sp;
  glm::vec3 p = sp.p;
  // Toward the side the smooth normal faces: the lifted point lies on that side, also when
  // wi is just below the flat facet (the rays that would otherwise hit their own mesh).
  if (ctx_.scene.render.shadowTerminator == ShadowTerminatorFix::Hanika && glm::dot(wi, sp.n) > 0)
    p = ctx_.geometry.smoothSurfacePoint(s.hit, sp.p);
  const glm::vec3 o = spawnOrigin(p, sp.ng, wi);
  if (!std::isfinite(dist))
    return !ctx_.accel.occluded(o, wi, 0.0f, std::numeric_limits<float>::infinity());
  // A light at a finite distance: aim at the sampled point itself and stop short of it (so
  // the light does not shadow itself). The ray leaves from o, lifted by the terminator fix and
  // offset, not from the hit: the same direction and length from there would pass beside the
  // point or reach through the light's surface and find the light itself (glossy highlights
  // of area lights on smooth meshes lost up to 90 % of their next-event estimate).
  const glm::vec3 toLight = sp.p + wi * dist - o;
  const float length = glm::length(toLight);
  if (!(length > 0.0f)) return true;
  return !ctx_.accel.occluded(o, toLight / length, 0.0f, length * (1 - 1e-4f));
}

}  // namespace relief

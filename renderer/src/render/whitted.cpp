// Whitted-style ray tracing: at each hit, direct light from every light (one sample each,
// shadow rays), then follow the specular lobe (mirror or refraction, chosen by the BSDF's
// own Fresnel sampling) until a non-specular surface or the depth limit.
#include "render/integrator.h"

namespace relief {

namespace {

class WhittedIntegrator final : public Integrator {
 public:
  using Integrator::Integrator;

  RadianceSample Li(const Ray& cameraRay, Sampler& sampler, Arena& arena,
                    RayCounts& counts) const override {
    RadianceSample out;
    Color beta(1);
    Ray ray = cameraRay;
    const int maxDepth = ctx_.scene.render.maxDepth;
    for (int depth = 0; depth < maxDepth; ++depth) {
      ++(depth == 0 ? counts.camera : counts.bounce);
      SurfaceInfo s;
      if (!trace(ray, arena, &s, depth == 0 ? RayKind::Camera : RayKind::Secondary)) {
        out.L += beta * ctx_.lights.escaped(ray.d);
        break;
      }
      if (depth == 0) recordFirstHit(s, &out);
      out.L += beta * emitted(s);
      if (!s.bsdf) break;
      const uint32_t flags = s.bsdf->flags();
      const glm::vec3 wo = s.sp.wo;
      if (flags & (kDiffuse | kGlossy)) {
        const glm::vec3 litSide = glm::dot(s.sp.ng, wo) < 0 ? -s.sp.ng : s.sp.ng;
        for (size_t i = 0; i < ctx_.lights.size(); ++i) {
          const Light& light = ctx_.lights.light(i);
          LightSample ls;
          if (!light.sampleFrom(s.sp.p, litSide, sampler.get2D(dims::light(depth) + 1), &ls) ||
              !(ls.pdf > 0))
            continue;
          const Color f = s.bsdf->eval(wo, ls.wi);
          if (isBlack(f) || isBlack(ls.L)) continue;
          if (!visible(s, ls.wi, ls.dist, counts)) continue;
          out.L += beta * f * ls.L / ls.pdf;
        }
      }
      if (!(flags & kSpecular)) break;
      BsdfSample bs;
      if (!s.bsdf->sample(wo, sampler.get3D(dims::bsdf(depth)), &bs) || !(bs.lobe & kSpecular))
        break;
      beta *= bs.weight;
      if (isBlack(beta) || !isFinite(beta)) break;
      ray = spawn(s, ray, bs.wi, 0.0f);
    }
    dropNonFinite(&out, counts);
    return out;
  }
};

}  // namespace

std::unique_ptr<Integrator> makeWhittedIntegrator(const RenderContext& ctx) {
  return std::make_unique<WhittedIntegrator>(ctx);
}

}  // namespace relief

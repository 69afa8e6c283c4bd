// Unidirectional path tracing (pbrt-v3's PathIntegrator): next-event estimation to every
// light when there are at most LightSet::kSampleEveryLight, else to one chosen by its
// estimated contribution at the point (LightSet::chooseFrom); BSDF sampling; both combined
// with the power heuristic; Russian roulette from the fourth bounce on.
#include "render/integrator.h"

namespace relief {

namespace {

class PathIntegrator final : public Integrator {
 public:
  using Integrator::Integrator;

  RadianceSample Li(const Ray& cameraRay, Sampler& sampler, Arena& arena,
                    RayCounts& counts) const override {
    RadianceSample out;
    Color beta(1);
    Ray ray = cameraRay;
    bool specularBounce = true;  // the camera ray sees emitters unweighted
    float prevPdf = 0;
    glm::vec3 prevP(0), prevN(0), prevChoiceN(0);
    const int maxDepth = ctx_.scene.render.maxDepth;
    for (int depth = 0;; ++depth) {
      ++(depth == 0 ? counts.camera : counts.bounce);
      SurfaceInfo s;
      if (!trace(ray, arena, &s, depth == 0 ? RayKind::Camera : RayKind::Secondary)) {
        const Color Le = ctx_.lights.escaped(ray.d);
        if (!isBlack(Le)) {
          float w = 1;
          if (!specularBounce && ctx_.lights.environment()) {
            const float lightPdf =
                ctx_.lights.nextEventPmf(prevP, prevChoiceN,
                                         size_t(ctx_.lights.environmentIndex())) *
                ctx_.lights.environment()->pdfFrom(prevP, prevN, ray.d, 0, glm::vec3(0));
            w = powerHeuristic(prevPdf, lightPdf);
          }
          out.L += beta * Le * w;
        }
        break;
      }
      if (depth == 0) recordFirstHit(s, &out);
      const Color Le = emitted(s);
      if (!isBlack(Le)) {
        float w = 1;
        if (!specularBounce && s.record->light >= 0) {
          const Light& light = ctx_.lights.light(size_t(s.record->light));
          const float lightPdf =
              ctx_.lights.nextEventPmf(prevP, prevChoiceN, size_t(s.record->light)) *
              light.pdfFrom(prevP, prevN, ray.d, s.hit.t, s.sp.ng);
          w = powerHeuristic(prevPdf, lightPdf);
        }
        out.L += beta * Le * w;
      }
      if (!s.bsdf || depth + 1 >= maxDepth) break;
      const uint32_t flags = s.bsdf->flags();
      const glm::vec3 wo = s.sp.wo;
      // The geometric normal on the viewer's side: where lights that know the surface aim.
      const glm::vec3 litSide = glm::dot(s.sp.ng, wo) < 0 ? -s.sp.ng : s.sp.ng;
      // Lights are chosen by what they give this side; surfaces that transmit see both.
      const glm::vec3 choiceN = (flags & kTransmission) ? glm::vec3(0.0f) : litSide;

      // Next-event estimation: every light when there are few, else one chosen.
      if (flags & (kDiffuse | kGlossy)) {
        auto direct = [&](const Light* light, float pmf, const glm::vec2& u) {
          LightSample ls;
          if (!light || !light->sampleFrom(s.sp.p, litSide, u, &ls) || !(ls.pdf > 0) ||
              isBlack(ls.L))
            return;
          const Color f = s.bsdf->eval(wo, ls.wi);
          if (isBlack(f) || !visible(s, ls.wi, ls.dist, counts)) return;
          const float lightPdf = pmf * ls.pdf;
          const float w = ls.delta ? 1.0f : powerHeuristic(lightPdf, s.bsdf->pdf(wo, ls.wi));
          out.L += beta * f * ls.L * (w / lightPdf);
        };
        const glm::vec3 ul = sampler.get3D(dims::light(depth));
        if (ctx_.lights.samplesEveryLight()) {
          for (size_t i = 0; i < ctx_.lights.size(); ++i)
            direct(&ctx_.lights.light(i), 1.0f,
                   i == 0 ? glm::vec2(ul.y, ul.z) : sampler.get2D(dims::extraLight(depth, int(i))));
        } else {
          float pmf;
          const Light* light = ctx_.lights.chooseFrom(s.sp.p, choiceN, ul.x, &pmf);
          direct(light, pmf, glm::vec2(ul.y, ul.z));
        }
      }

      // Continue the path.
      BsdfSample bs;
      if (!s.bsdf->sample(wo, sampler.get3D(dims::bsdf(depth)), &bs)) break;
      beta *= bs.weight;
      if (isBlack(beta) || !isFinite(beta)) break;
      specularBounce = (bs.lobe & kSpecular) != 0;
      prevPdf = bs.pdf;
      prevP = s.sp.p;
      prevN = litSide;
      prevChoiceN = choiceN;
      // Rough bounces widen the ray cone (used for texture filtering further down the path).
      const float extraSpread = specularBounce ? 0.0f : (bs.lobe & kDiffuse) ? 0.25f : 0.05f;
      ray = spawn(s, ray, bs.wi, extraSpread);

      if (depth >= 3) {
        const float q = std::max(0.05f, 1.0f - std::max(beta.x, std::max(beta.y, beta.z)));
        if (sampler.get1D(dims::roulette(depth)) < q) break;
        beta /= 1 - q;
      }
    }
    dropNonFinite(&out, counts);
    return out;
  }
};

}  // namespace

std::unique_ptr<Integrator> makePathIntegrator(const RenderContext& ctx) {
  return std::make_unique<PathIntegrator>(ctx);
}

}  // namespace relief

// Microfacet-based normal mapping (Schüssler, Heitz, Hanika, Dachsbacher, "Microfacet-based
// Normal Mapping for Robust Monte Carlo Path Tracing", ACM TOG 36(6), SIGGRAPH Asia 2017),
// header-only, for the relief wrappers (`bump`, `normalmap`, `parallax`, `pom`; "model":
// "microfacet"). Selected through shared/normal_fixes.h.
//
// Model (paper §3–4). The perturbed normal ωp is not used as a shading normal but as one facet
// of a microsurface over the unperturbed normal n; a second, tangent facet
//     ωt = −(ωp − (ωp·n) n) / |ωp − (ωp·n) n|        (perpendicular to n, facing ωp's slope)
// closes the groove so that the microsurface's mean normal is n. The facets have areas
// 1/⟨ωp, n⟩ and sin θp/⟨ωp, n⟩ (projected area 1), which gives
//     λp(ω) = ⟨ω, ωp⟩⁺ / (⟨ω, ωp⟩⁺ + ⟨ω, ωt⟩⁺ sin θp)        probability that a ray from ω hits ωp,
//     G1(ω) = min(1, ⟨ω, n⟩⁺ ⟨ωp, n⟩ / (⟨ω, ωp⟩⁺ + ⟨ω, ωt⟩⁺ sin θp))   probability that it leaves,
// the same for either facet. Light scatters on ωp with the wrapped material's BSDF in ωp's frame.
// The tangent facet is, as in the paper's explicit variant, a perfect mirror ("mirror", the
// default), or the same BSDF in ωt's own frame ("same"; a second Bsdf from the arena). Nothing is
// ever evaluated with wo below the facet it scatters on, so there are no black pixels, and no light
// reaches wi below n (no leaks).
//
// Evaluation. Paths with exactly one scattering on a non-mirror facet are explicit: for the
// mirror, i→p→o, i→p→t→o, i→t→p→o and i→t→p→t→o (the paper's and the authors' reference code's
// three terms, plus the fourth, which is as explicit):
//     λp(wo)·[f(wo, wi) G1(wi) + f(wo, R wi) (1 − G1(R wi)) G1(wi)]
//   + λt(wo)·[f(R wo, wi) G1(wi) + f(R wo, R wi) (1 − G1(R wi)) G1(wi)],   R = mirror about ωt;
// for "same", λp f_p(wo, wi) G1(wi) + λt f_t(wo, wi) G1(wi). These alone lose energy fast with
// the tilt: a white Lambertian facet keeps 0.87 of the light at θp = 30°, 0.64 at 50° and 0.34
// at 70° (measured), so the higher orders are added as in the paper's stochastic evaluation:
// a random walk on the microsurface (escape with probability G1, else on to the other facet;
// here weighted by the probability of staying, with Russian roulette) with next-event
// estimation toward wi at every further scattering. Its random numbers come from a hash of
// (wo, wi), so eval() is an unbiased estimate and still a pure function.
//
// Sampling. A mixture whose density pdf() returns exactly, so that the sample weight is
// eval / pdf and MIS and the chi-square test hold: with probability d the cosine lobe about n
// (the higher orders reach every direction; d is about their share of the light, 1 − cos θp
// for the mirror, and at least 0.2), otherwise the facet hit first is chosen by λp (a hit on
// the mirror turns wo into R wo on ωp), the wrapped BSDF is sampled on that facet and, for the
// mirror, the sample is sent through R with probability 1 − G1. Dirac lobes (smooth metal,
// glass, a smooth coat) are followed through the facets by a random walk; a Dirac path that
// turns continuous is left to eval() (whose walk includes it), so only paths whose *last*
// scattering is a Dirac lobe after a continuous one are missing (a smooth coat's reflectance
// times the multiple-scattering share).
//
// Measured (tests/materials/microfacet_normal_mapping_test.cpp): white furnace of a Lambertian
// facet 0.992–1.008 for tilts up to 70° at every view ("same": 0.993–1.009). What it looks
// like: with the mirror, a Lambertian groove seen from above sends back what the flat surface
// would (the mirror hands all the light to ωp), so diffuse relief mostly fades; glossy relief
// shows, including corner (retro-)reflections between ωp and the mirror. "same" keeps more
// diffuse relief but is darker and noisier. The higher orders are one walk per evaluation:
// noisier than the plain normal, most with glossy bases on steep maps.
//
// Limits, and why: ωp is limited to 80° from n (steeper grooves are deeper than 5.7 : 1, and a
// white facet still holds 0.2% of the light after the walk's 32 scatterings); a refraction
// leaves the microsurface (nothing shadows below it). wo below n gives zero: callers fall back
// to the unperturbed material there. All directions are world space, unit, with n on the
// viewer's side (n·wo > 0), as the material would see them.
#pragma once

#include <relief/bsdf_math.h>
#include <relief/plugin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace relief {
namespace mfnm {

enum class TangentFacet { Mirror, Same };

inline constexpr float kMaxTiltDegrees = 80.0f;
inline constexpr int kMaxScatterings = 32;
inline constexpr float kDefensiveProbability = 0.2f;
inline constexpr float kRouletteLevel = 0.1f;  // walk throughput below which roulette starts

// ---------------------------------------------------------------------------------------
// Deterministic random numbers for the walks: PCG32 (O'Neill 2014) seeded by a hash of the
// query, so that eval(wo, wi) is a function of its arguments.
class WalkRng {
 public:
  explicit WalkRng(uint64_t seed) {
    nextUint();
    state_ += seed;
    nextUint();
  }
  uint32_t nextUint() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + 1442695040888963407ULL;
    const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = uint32_t(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  float uniform() { return float(nextUint() >> 8) * 0x1p-24f; }  // [0, 1)
  vec3 next3() {
    const float a = uniform(), b = uniform();
    return vec3(a, b, uniform());
  }

 private:
  uint64_t state_ = 0;
};

inline uint64_t mix64(uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
inline uint64_t hashVectors(const vec3& a, const vec3& b, uint64_t salt = 0) {
  const float values[6] = {a.x, a.y, a.z, b.x, b.y, b.z};
  uint64_t h = 0x9e3779b97f4a7c15ULL ^ salt;
  for (float v : values) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    h = mix64(h ^ bits);
  }
  return h;
}

inline bool isFiniteColor(const Color& c) {
  return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z);
}

// ---------------------------------------------------------------------------------------
// The two-facet microsurface (world space, viewer side).
struct Microsurface {
  vec3 n{0, 0, 1};   // macrosurface normal (the unperturbed shading normal)
  vec3 p{0, 0, 1};   // perturbed facet ωp
  vec3 t{-1, 0, 0};  // tangent facet ωt, perpendicular to n
  float cosP = 1, sinP = 0;

  // False when ωp is within 1e-4 rad of ±n or not finite: no tangent facet is defined.
  static bool make(const vec3& n, const vec3& perturbed, Microsurface* out) {
    const vec3 tangential = perturbed - n * glm::dot(perturbed, n);
    const float len = glm::length(tangential);
    const float cosP = glm::dot(perturbed, n);
    if (!(len > 1e-4f * std::fabs(cosP)) || !(len > 0) || !std::isfinite(len) ||
        !std::isfinite(cosP))
      return false;
    const vec3 dir = tangential / len;
    // Clamp the tilt (this also lifts a normal below the horizon back to 80°).
    static const float kMinCos = std::cos(kMaxTiltDegrees * kPi / 180.0f);
    float c = cosP / std::sqrt(cosP * cosP + len * len);
    float s = len / std::sqrt(cosP * cosP + len * len);
    if (c < kMinCos) {
      c = kMinCos;
      s = std::sqrt(1.0f - c * c);
    }
    out->n = n;
    out->p = glm::normalize(n * c + dir * s);
    out->t = -dir;
    out->cosP = glm::dot(out->p, n);
    out->sinP = std::sqrt(std::max(0.0f, 1.0f - out->cosP * out->cosP));
    return true;
  }

  // Projected areas (up to the common 1/cos θp) of ωp and ωt seen from w.
  float areaP(const vec3& w) const { return std::max(0.0f, glm::dot(w, p)); }
  float areaT(const vec3& w) const { return std::max(0.0f, glm::dot(w, t)) * sinP; }

  float G1(const vec3& w) const {
    const float wz = glm::dot(w, n);
    if (!(wz > 0)) return 0.0f;
    const float visible = areaP(w) + areaT(w);
    if (!(visible > 0)) return 0.0f;
    return std::min(1.0f, wz * cosP / visible);
  }
  // Probabilities that a ray arriving from w hits ωp / ωt first (both 0 when w is below).
  struct Split {
    float p = 0, t = 0;
  };
  Split split(const vec3& w) const {
    const float ap = areaP(w), at = areaT(w), sum = ap + at;
    if (!(sum > 0)) return {};
    return {ap / sum, at / sum};
  }
  vec3 mirror(const vec3& w) const { return w - 2.0f * glm::dot(w, t) * t; }
};

// ---------------------------------------------------------------------------------------
class MicrofacetNormalBsdf final : public Bsdf {
 public:
  // onT null: the tangent facet is a mirror. Both BSDFs must outlive this one (same arena).
  MicrofacetNormalBsdf(const Microsurface& surface, const Bsdf* onP, const Bsdf* onT)
      : m_(surface), onP_(onP), onT_(onT) {}

  Color eval(const vec3& wo, const vec3& wi) const override {
    if (!valid(wo, wi)) return Color(0);
    return singleScattering(wo, wi) + multipleScattering(wo, wi);
  }

  float pdf(const vec3& wo, const vec3& wi) const override {
    if (!valid(wo, wi)) return 0.0f;
    const Microsurface::Split s = m_.split(wo);
    float q = 0;
    auto branch = [&](float weight, int k, const vec3& a) {
      if (!(weight > 0)) return;
      const vec3& fn = normal(k);
      if (glm::dot(wi, m_.n) > 0) {
        if (glm::dot(wi, fn) > 0)
          q += weight * facet(k).pdf(a, wi) * (mirrorFacet() ? m_.G1(wi) : 1.0f);
        if (mirrorFacet()) {
          const vec3 r = m_.mirror(wi);
          const float hit = 1.0f - m_.G1(r);
          if (hit > 0 && glm::dot(r, fn) > 0) q += weight * facet(k).pdf(a, r) * hit;
        }
      } else if (glm::dot(wi, fn) < 0) {
        q += weight * facet(k).pdf(a, wi);
      }
    };
    branch(s.p, 0, wo);
    if (mirrorFacet())
      branch(s.t, 0, m_.mirror(wo));
    else
      branch(s.t, 1, wo);
    const float d = defensive(wo);
    q *= 1.0f - d;
    const float cosN = glm::dot(wi, m_.n);
    if (cosN > 0) q += d * cosN * kInvPi;
    return std::isfinite(q) ? q : 0.0f;
  }

  bool sample(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (!(glm::dot(wo, m_.n) > 0)) return false;
    const uint32_t fl = flags();
    const float d = defensive(wo);
    float ux = u.x;
    vec3 wi;
    uint32_t lobe;
    float eta = 1.0f;
    if (ux < d) {
      wi = Frame::fromNormal(m_.n).toWorld(bsdf::squareToCosineHemisphere(vec2(u.y, u.z)));
      lobe = kReflection | ((fl & kDiffuse) ? kDiffuse : kGlossy);
    } else {
      ux = (ux - d) / (1.0f - d);
      const Microsurface::Split s = m_.split(wo);
      int k = 0;
      vec3 a = wo;
      if (ux < s.p) {
        ux /= s.p;
      } else {
        if (!(s.t > 0)) return false;
        ux = (ux - s.p) / s.t;
        if (mirrorFacet())
          a = m_.mirror(wo);
        else
          k = 1;
      }
      ux = std::min(ux, 0x1.fffffep-1f);
      BsdfSample bs;
      if (!facet(k).sample(a, vec3(ux, u.y, u.z), &bs)) return false;
      if (bs.lobe & kSpecular) return followDirac(wo, k, bs, u, out);
      wi = bs.wi;
      if (glm::dot(wi, normal(k)) > 0) {
        if (mirrorFacet() && WalkRng(hashVectors(u, wo, 1)).uniform() >= m_.G1(wi))
          wi = m_.mirror(wi);
        if (!(glm::dot(wi, m_.n) > 0)) return false;
      } else {
        if (!(glm::dot(wi, m_.n) < 0)) return false;
        eta = bs.eta;
      }
      lobe = bs.lobe;
    }
    const float q = pdf(wo, wi);
    if (!(q > 0)) return false;
    const Color f = eval(wo, wi);
    const Color weight = f / q;
    if (!isFiniteColor(weight)) return false;
    out->wi = wi;
    out->pdf = q;
    out->weight = weight;
    out->lobe = lobe;
    out->eta = eta;
    return true;
  }

  uint32_t flags() const override { return onP_->flags(); }
  Color albedo() const override { return onP_->albedo(); }
  vec3 shadingNormal() const override { return onP_->shadingNormal(); }

  // The explicit part of eval() (one scattering on a non-mirror facet) and the random-walk
  // estimate of the rest; public for tests and measurements.
  Color singleScattering(const vec3& wo, const vec3& wi) const {
    const Microsurface::Split s = m_.split(wo);
    Color v(0);
    if (s.p > 0) v += s.p * lastScattering(0, wo, wi);
    if (s.t > 0)
      v += s.t * (mirrorFacet() ? lastScattering(0, m_.mirror(wo), wi) : lastScattering(1, wo, wi));
    return v;
  }
  Color multipleScattering(const vec3& wo, const vec3& wi) const {
    WalkRng rng(hashVectors(wo, wi));
    const Microsurface::Split s = m_.split(wo);
    int k = 0;
    vec3 a = wo;
    if (rng.uniform() >= s.p) {
      if (!(s.t > 0)) return Color(0);
      if (mirrorFacet())
        a = m_.mirror(wo);  // the ray mirrored by ωt goes down: it hits ωp
      else
        k = 1;
    }
    Color throughput(1), sum(0);
    for (int scattering = 1; scattering < kMaxScatterings; ++scattering) {
      BsdfSample bs;
      if (!facet(k).sample(a, rng.next3(), &bs)) break;
      const vec3 b = bs.wi;
      if (!(glm::dot(b, normal(k)) > 0)) break;  // refracted: it leaves the microsurface
      // What escapes here was counted by the previous vertex; the rest goes on, weighted by
      // the probability of staying (rather than a coin toss: less variance).
      float stay = 1.0f - m_.G1(b);
      if (mirrorFacet()) {
        const vec3 r = m_.mirror(b);
        stay *= 1.0f - m_.G1(r);
        a = -r;
      } else {
        a = -b;
        k = 1 - k;
      }
      if (!(stay > 0)) break;
      throughput *= bs.weight * stay;
      if (!isFiniteColor(throughput)) break;
      if (!(glm::dot(a, normal(k)) > 0)) break;  // round-off at a facet's horizon
      sum += throughput * lastScattering(k, a, wi);
      // Russian roulette once little is left.
      const float level = std::max(throughput.x, std::max(throughput.y, throughput.z));
      if (level < kRouletteLevel) {
        const float survive = level / kRouletteLevel;
        if (!(rng.uniform() < survive)) break;
        throughput /= survive;
      }
    }
    return isFiniteColor(sum) ? sum : Color(0);
  }

  const Microsurface& microsurface() const { return m_; }

 private:
  bool mirrorFacet() const { return onT_ == nullptr; }
  const Bsdf& facet(int k) const { return k == 0 || !onT_ ? *onP_ : *onT_; }
  const vec3& normal(int k) const { return k == 0 ? m_.p : m_.t; }
  // The share of the cosine lobe about n in the sampling mixture: roughly the share of the
  // light the higher orders carry (measured for a Lambertian facet, the single scatterings
  // keep about cos θp of it on ωp, about half on a vertical facet), at least 0.2.
  float defensive(const vec3& wo) const {
    if (!(flags() & (kDiffuse | kGlossy))) return 0.0f;
    const Microsurface::Split s = m_.split(wo);
    const float single = s.p * m_.cosP + s.t * (mirrorFacet() ? m_.cosP : 0.5f);
    return std::clamp(1.0f - single, kDefensiveProbability, 0.8f);
  }
  bool valid(const vec3& wo, const vec3& wi) const {
    if (!(glm::dot(wo, m_.n) > 0)) return false;
    // Below the macrosurface only a refraction arrives.
    return glm::dot(wi, m_.n) > 0 || (flags() & kTransmission);
  }

  // Light arriving at facet k from a (pointing back along the path) and leaving toward wi:
  // straight out, or (mirror) via the tangent facet.
  Color lastScattering(int k, const vec3& a, const vec3& wi) const {
    const Bsdf& f = facet(k);
    const vec3& fn = normal(k);
    if (!(glm::dot(wi, m_.n) > 0)) return glm::dot(wi, fn) < 0 ? f.eval(a, wi) : Color(0);
    const float leave = m_.G1(wi);
    if (!(leave > 0)) return Color(0);
    Color v(0);
    if (glm::dot(wi, fn) > 0) v += f.eval(a, wi);
    if (mirrorFacet()) {
      const vec3 r = m_.mirror(wi);
      const float hit = 1.0f - m_.G1(r);
      if (hit > 0 && glm::dot(r, fn) > 0) v += f.eval(a, r) * hit;
    }
    return v * leave;
  }

  // A Dirac sample on facet k followed through the microsurface while it stays Dirac.
  bool followDirac(const vec3& wo, int k, BsdfSample bs, const vec3& u, BsdfSample* out) const {
    WalkRng rng(hashVectors(u, wo, 2));
    Color throughput = bs.weight;
    float probability = bs.pdf;
    auto emit = [&](const vec3& wi, uint32_t side, float eta) {
      if (!isFiniteColor(throughput)) return false;
      out->wi = wi;
      out->weight = throughput;
      out->pdf = probability;
      out->lobe = kSpecular | side;
      out->eta = eta;
      return true;
    };
    for (int scattering = 0; scattering < kMaxScatterings; ++scattering) {
      const vec3 b = bs.wi;
      if (!(glm::dot(b, normal(k)) > 0)) {  // refracted
        if (!(glm::dot(b, m_.n) < 0)) return false;
        return emit(b, kTransmission, bs.eta);
      }
      if (rng.uniform() < m_.G1(b)) return emit(b, kReflection, 1.0f);
      vec3 a;
      if (mirrorFacet()) {
        const vec3 r = m_.mirror(b);
        if (rng.uniform() < m_.G1(r)) return emit(r, kReflection, 1.0f);
        a = -r;
      } else {
        a = -b;
        k = 1 - k;
      }
      if (!(glm::dot(a, normal(k)) > 0)) return false;
      if (!facet(k).sample(a, rng.next3(), &bs)) return false;
      if (!(bs.lobe & kSpecular)) return false;  // continuous from here: eval() has it
      throughput *= bs.weight;
      probability *= bs.pdf;
    }
    return false;
  }

  Microsurface m_;
  const Bsdf* onP_;
  const Bsdf* onT_;
};

// ---------------------------------------------------------------------------------------
// The microfacet-normal-mapped BSDF of `nested` at `sp`, whose perturbed normal is `perturbed`
// (unit, on the side of sp.n, like sp.n itself) with the frame's s along `tangent`. Falls back
// to the wrapped material's own BSDF (unperturbed) when wo is below sp.n and to the plain
// perturbed normal when it is within 1e-4 rad of sp.n. Allocates one Bsdf per facet ("same")
// or one ("mirror") plus the wrapper in `arena`.
inline const Bsdf* microfacetNormalBsdf(const Material& nested, const ShadingPoint& sp,
                                        const vec3& perturbed, const vec3& tangent,
                                        TangentFacet tangentFacet, Arena& arena) {
  const float side = sp.frontFace ? 1.0f : -1.0f;
  const vec3 n = sp.n * side;
  if (!(glm::dot(sp.wo, n) > 0)) return nested.bsdf(sp, arena);
  Microsurface m;
  if (!Microsurface::make(n, perturbed * side, &m)) {
    if (!(glm::dot(perturbed, sp.n) > 0.5f)) return nested.bsdf(sp, arena);
    ShadingPoint onP = sp;
    onP.n = perturbed;
    onP.frame = Frame::fromNormalTangent(onP.n, tangent);
    return nested.bsdf(onP, arena);
  }
  ShadingPoint onP = sp;
  onP.n = m.p * side;
  onP.frame = Frame::fromNormalTangent(onP.n, tangent);
  const Bsdf* bp = nested.bsdf(onP, arena);
  if (!bp) return nullptr;
  const Bsdf* bt = nullptr;
  if (tangentFacet == TangentFacet::Same) {
    ShadingPoint onT = sp;
    onT.n = m.t * side;
    onT.frame = Frame::fromNormalTangent(onT.n, tangent);
    bt = nested.bsdf(onT, arena);
    if (!bt) return bp;
  }
  return arena.make<MicrofacetNormalBsdf>(m, bp, bt);
}

}  // namespace mfnm
}  // namespace relief

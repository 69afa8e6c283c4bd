// Fixes for the ways bump and normal mapping fail in a path tracer, header-only, shared by the
// relief wrappers (`bump`, `normalmap`, `parallax`, `pom`) as plugin options: the one place
// they are documented (kFixParams below is their row in each plugin's parameter table). A
// wrapper computes its perturbed normal and hands it, with the hit and the material it wraps,
// to shadePerturbed(), which applies the options and returns the BSDF.
//
// The failures: a perturbed normal that faces away from the viewer (wo below it: the wrapped
// BSDF sees wo in its lower hemisphere and returns black, at grazing views), light leaking to
// the dark side (a lobe around the tilted normal reaching below the surface), the bump
// terminator (a perturbed normal sees a light the surface cannot: hard, faceted shadow edges
// where the response steps from its bumped value to 0 at the horizon), energy gain or loss.
//
// Options (parameters of the four wrappers; Options::fromParams reads them). The
// defaults are chosen on measurements: FLIP against the displacement render, averaged over the
// nine scenes of scenes/studies/failure-modes.json (`bump`, 160×120, 16 spp; `normalmap` ranks
// the same), each option switched against the defaults of the others. With every fix off the
// mean is 0.118 and 4503 pixels are black that the reference lights; with the defaults 0.104
// and 175 (all on bump-terminator, where true bumps poke into the light past the smooth
// terminator: no shading normal can light those).
//   model             "classic" | "microfacet"                                 default "classic"
//       classic: the perturbed normal is the shading normal, with the fixes below.
//       microfacet: Schüssler et al. 2017, shared/microfacet_normal_mapping.h: the perturbed
//       normal is one facet of a microsurface with a tangent facet; energy conserving, no
//       black pixels and no leaks by construction (the classic fixes do not apply to it).
//       Not the default: it is a different surface, not a fix of this one — the mirror facet
//       flattens diffuse relief and retro-reflects glossy highlights (mean FLIP 0.143; 0.147
//       with "same") — it costs a random walk per evaluation (1.2–2.5× the render time of the
//       stress scenes) and it is noisier.
//   tangent_facet     "mirror" | "same"   microfacet only: the tangent facet is a perfect
//       mirror (the paper's explicit variant) or has the wrapped BSDF too       default "mirror"
//   flip_invalid      bool    Schüssler et al. 2017 §3, Mitsuba 3's flip_invalid_normals: when
//       wo is below the perturbed normal (and above n), mirror the normal about n, which puts
//       wo above it; n itself if that fails too (a normal below the horizon). No black pixels
//       at grazing views; the relief there shows mirrored. Alone it takes grazing from 509
//       black pixels to 0 (FLIP 0.157 to 0.094). With valid_reflection on, the mean is a tie
//       (0.1042 with, 0.1039 without), but grazing, the view it is for, improves from 0.097
//       to 0.089; it also keeps wo above the normal when valid_reflection is off.  default true
//   terminator        "none" | "conty" | "chiang"   a shadowing factor G on the BSDF (eval and
//       sample weight, not the pdf) for light on the perturbed normal's side, with n the
//       unperturbed normal and ns the perturbed one:                             default "none"
//       conty: Conty Estevez, Pierce, Kulla 2019, "A Microfacet-Based Shadowing Function to
//         Solve the Bump Terminator Problem" (Ray Tracing Gems ch. 12, listing 12-1): the bumps
//         as GGX microfacets with α² = clamp(tan²(n, ns) / 8, 0, 1) shadowing each other,
//         G = 2 / (1 + sqrt(1 + α² tan² θi)), θi the angle of wi to n.
//       chiang: Chiang, Li, Burley 2019, "Taming the Shadow Terminator" (Cycles' bump
//         shadowing): g = (n·wi) / ((ns·wi)(n·ns)); G = 1 for g ≥ 1, 0 for g ≤ 0, else the
//         smooth −g³ + g² + g: only normals tilted toward the light are touched.
//       Both take the response to 0 continuously as wi reaches n's horizon, where it would
//       otherwise step from its bumped value to 0 (the faceted edge); chiang the most smoothly.
//       Off by default because both move bump and normal mapping away from displacement, on
//       bump-terminator too: true bumps poke into the light past the smooth terminator and
//       throw ragged shadows, which the step resembles more than a soft fade (mean FLIP 0.104
//       with none, 0.109 conty, 0.112 chiang; bump-terminator 0.030 / 0.036 / 0.044 and 175 /
//       211 / 226 black pixels). For the soft look take conty: closer to displacement than
//       chiang on average and on seven of the nine scenes; it is Mitsuba 3's default.
//   valid_reflection  bool    Cycles' ensure_valid_reflection (Keller et al. 2017, "The Iray
//       Light Transport Simulation and Rendering System", bump map correction): bend the
//       normal toward ng just enough that the mirror reflection of wo is at least
//       min(0.9 (wo·ng), 0.01) above the geometric surface, so glossy and mirror lobes no
//       longer point into it. Mean FLIP 0.104 with it, 0.106 without.             default true
//   leak_guard        bool    Mitsuba 3's orientation check: no light when wi is on different
//       sides of the unperturbed and the perturbed normal (a reflection lobe reaching below
//       the surface, or a refraction staying above it). On for correctness — light under a
//       floor or inside a closed mesh must not shine through; the mean FLIP is the same either
//       way (0.1042), and the mean energy error against displacement is lower with it (0.027
//       against 0.032: without it steep-normals gains 13%).                        default true
// The classic fixes are applied in the order flip_invalid, valid_reflection (both change the
// normal handed to the wrapped material), then terminator and leak_guard (a thin Bsdf wrapper).
// With no perturbation (normal == n, and no bend) the wrapped BSDF is returned as it is.
//
// Conventions: normals and directions are world space and unit; the perturbed normal comes on
// the side of sp.n (as sp.n itself), and everything is turned to the viewer's side
// (sp.frontFace) internally, as the wrapped material will do.
//
// In a scene, on a relief: "relief": {"height": ..., "bump": {"terminator": "conty"},
// "normal": {"model": "microfacet"}}; on a wrapper: {"type": "bump", ..., "leak_guard": false}.
// With every fix off ("flip_invalid": false, "terminator": "none", "valid_reflection": false,
// "leak_guard": false) the perturbed normal is used as it is, the classic artefacts included.
#pragma once

#include <relief/bsdf_math.h>
#include <relief/plugin.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "microfacet_normal_mapping.h"

namespace relief {
namespace normalfix {

// The options' rows in the parameter table of every plugin that reads them (Options::fromParams).
inline constexpr ParamDoc kFixParams[] = {
    {"model", "string", "\"classic\"",
     "\"classic\": the perturbed normal is the shading normal, with the fixes below; "
     "\"microfacet\": Schüssler et al. 2017, the perturbed normal as one facet of a microsurface "
     "(energy conserving, noisier)"},
    {"tangent_facet", "string", "\"mirror\"",
     "microfacet only: the tangent facet is a mirror (\"mirror\") or has the wrapped BSDF too "
     "(\"same\")"},
    {"flip_invalid", "bool", "true",
     "classic only: a normal the viewer is below is mirrored about the unperturbed one (Schüssler "
     "et al. 2017, Mitsuba 3)"},
    {"terminator", "string", "\"none\"",
     "classic only: \"none\", \"conty\" (Conty Estevez et al. 2019) or \"chiang\" (Chiang et al. "
     "2019) shadowing of the bump terminator"},
    {"valid_reflection", "bool", "true",
     "classic only: the normal is bent so the mirror reflection of wo stays above the surface "
     "(Cycles, Keller et al. 2017)"},
    {"leak_guard", "bool", "true",
     "classic only: no light from directions on different sides of the unperturbed and the "
     "perturbed normal (Mitsuba 3)"},
};
inline constexpr ParamGroup kFixGroup =
    paramGroup("fixes for the perturbed normal (materials/shared/normal_fixes.h)", kFixParams);

enum class Model { Classic, Microfacet };
enum class Terminator { None, Conty, Chiang };

struct Options {
  Model model = Model::Classic;
  mfnm::TangentFacet tangentFacet = mfnm::TangentFacet::Mirror;
  bool flipInvalid = true;
  Terminator terminator = Terminator::None;
  bool validReflection = true;
  bool leakGuard = true;

  // Every fix off: the plain perturbed normal (the behaviour before these fixes).
  static Options none() {
    Options o;
    o.flipInvalid = false;
    o.terminator = Terminator::None;
    o.validReflection = false;
    o.leakGuard = false;
    return o;
  }

  // Reads the keys documented above; fails (throws) on bad values.
  static Options fromParams(const Params& params) {
    Options o;
    const std::string model = params.getString("model", "classic");
    if (model == "classic") {
      o.model = Model::Classic;
    } else if (model == "microfacet") {
      o.model = Model::Microfacet;
    } else {
      params.fail("'model' must be \"classic\" or \"microfacet\", got \"" + model + "\"");
    }
    const std::string facet = params.getString("tangent_facet", "mirror");
    if (facet == "mirror") {
      o.tangentFacet = mfnm::TangentFacet::Mirror;
    } else if (facet == "same") {
      o.tangentFacet = mfnm::TangentFacet::Same;
    } else {
      params.fail("'tangent_facet' must be \"mirror\" or \"same\", got \"" + facet + "\"");
    }
    o.flipInvalid = params.getBool("flip_invalid", o.flipInvalid);
    const std::string terminator = params.getString("terminator", "none");
    if (terminator == "none") {
      o.terminator = Terminator::None;
    } else if (terminator == "conty") {
      o.terminator = Terminator::Conty;
    } else if (terminator == "chiang") {
      o.terminator = Terminator::Chiang;
    } else {
      params.fail("'terminator' must be \"none\", \"conty\" or \"chiang\", got \"" + terminator +
                  "\"");
    }
    o.validReflection = params.getBool("valid_reflection", o.validReflection);
    o.leakGuard = params.getBool("leak_guard", o.leakGuard);
    if (o.model == Model::Microfacet) {
      for (const char* key : {"flip_invalid", "terminator", "valid_reflection", "leak_guard"})
        if (params.has(key))
          params.warn(std::string("'") + key +
                      "' applies to \"model\": \"classic\" only; the microfacet model needs no "
                      "such fix; ignored");
    } else if (params.has("tangent_facet")) {
      params.warn("'tangent_facet' applies to \"model\": \"microfacet\" only; ignored");
    }
    return o;
  }
};

// ---------------------------------------------------------------------------------------
// The fixes as functions (all vectors on the viewer's side: n·wo > 0 for a valid view).

// flip_invalid: p mirrored about n when wo is below p (and above n); n when that fails too.
inline vec3 flipInvalidNormal(const vec3& n, const vec3& p, const vec3& wo) {
  if (glm::dot(wo, p) > 0 || !(glm::dot(wo, n) > 0)) return p;
  const vec3 mirrored = 2.0f * glm::dot(p, n) * n - p;
  if (glm::dot(wo, mirrored) > 0 && glm::dot(mirrored, n) > 0) return glm::normalize(mirrored);
  return n;
}

// valid_reflection: the normal, bent toward ng so that reflect(wo, normal) lies at least
// min(0.9 wo·ng, 0.01) above the geometric surface. The reflection is moved to that
// elevation keeping its azimuth about ng, and the normal is the half vector of wo and it,
// which reflects wo there exactly.
inline vec3 ensureValidReflection(const vec3& ng, const vec3& wo, const vec3& normal) {
  const float woz = glm::dot(wo, ng);
  if (!(woz > 0)) return normal;  // a view from below the geometry: nothing to aim for
  const float threshold = std::min(0.9f * woz, 0.01f);
  const vec3 r = bsdf::reflect(wo, normal);
  if (glm::dot(r, ng) >= threshold) return normal;
  vec3 flat = r - ng * glm::dot(r, ng);
  float len = glm::length(flat);
  if (!(len > 1e-6f)) {  // r along -ng: keep wo's azimuth opposite
    flat = -(wo - ng * woz);
    len = glm::length(flat);
    if (!(len > 1e-6f)) return ng;
  }
  const vec3 target = flat * (std::sqrt(1.0f - threshold * threshold) / len) + ng * threshold;
  const vec3 half = wo + target;
  const float hlen = glm::length(half);
  if (!(hlen > 1e-6f) || !std::isfinite(hlen)) return ng;
  return half / hlen;
}

// terminator "chiang": Chiang, Li, Burley 2019. n unperturbed, ns perturbed.
inline float chiangShadowing(const vec3& n, const vec3& ns, const vec3& wi) {
  const float cosGi = glm::dot(n, wi);
  if (!(cosGi > 0)) return 0.0f;
  const float denom = glm::dot(ns, wi) * glm::dot(n, ns);
  if (!(denom > 0)) return 1.0f;  // wi below ns, or ns below n's horizon: the BSDF decides
  const float g = cosGi / denom;
  if (!(g < 1.0f)) return 1.0f;
  const float g2 = g * g;
  return -g2 * g + g2 + g;
}

// terminator "conty": Conty Estevez, Pierce, Kulla 2019 (listing 12-1, with their clamps).
inline float contyShadowing(const vec3& n, const vec3& ns, const vec3& wi) {
  const float cosD = std::min(std::fabs(glm::dot(n, ns)), 1.0f);
  const float tan2D = cosD > 0 ? (1.0f - cosD * cosD) / (cosD * cosD) : 1e30f;
  const float alpha2 = std::clamp(0.125f * tan2D, 0.0f, 1.0f);
  const float cosI = std::clamp(std::fabs(glm::dot(n, wi)), 1e-6f, 1.0f);
  const float tan2I = (1.0f - cosI * cosI) / (cosI * cosI);
  return 2.0f / (1.0f + std::sqrt(1.0f + alpha2 * tan2I));
}

inline float terminatorShadowing(Terminator terminator, const vec3& n, const vec3& ns,
                                 const vec3& wi) {
  switch (terminator) {
    case Terminator::Chiang:
      return chiangShadowing(n, ns, wi);
    case Terminator::Conty:
      return contyShadowing(n, ns, wi);
    case Terminator::None:
      break;
  }
  return 1.0f;
}

// ---------------------------------------------------------------------------------------
// terminator and leak_guard around the wrapped BSDF. The factor G multiplies eval and the
// sample weight (as Mitsuba 3 does), not the pdf: weight = eval / pdf still holds.
class ClassicFixBsdf final : public Bsdf {
 public:
  // n: unperturbed normal, ns: the perturbed one handed to `base`, both on the viewer's side.
  ClassicFixBsdf(const Bsdf* base, const vec3& n, const vec3& ns, Terminator terminator,
                 bool leakGuard)
      : base_(base), n_(n), ns_(ns), terminator_(terminator), leakGuard_(leakGuard) {}

  Color eval(const vec3& wo, const vec3& wi) const override {
    if (leaks(wi)) return Color(0);
    const Color f = base_->eval(wo, wi);
    return f == Color(0) ? f : f * shadowing(wi);
  }
  float pdf(const vec3& wo, const vec3& wi) const override {
    return leaks(wi) ? 0.0f : base_->pdf(wo, wi);
  }
  bool sample(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    if (!base_->sample(wo, u, out)) return false;
    if (leaks(out->wi)) return false;
    out->weight *= shadowing(out->wi);
    return true;
  }
  uint32_t flags() const override { return base_->flags(); }
  Color albedo() const override { return base_->albedo(); }
  vec3 shadingNormal() const override { return base_->shadingNormal(); }
  const Bsdf& base() const { return *base_; }  // the wrapped material's own BSDF

 private:
  bool leaks(const vec3& wi) const {
    return leakGuard_ && ((glm::dot(wi, n_) > 0) != (glm::dot(wi, ns_) > 0));
  }
  float shadowing(const vec3& wi) const {
    // Reflection side only: a refraction is not shadowed by the bumps.
    if (terminator_ == Terminator::None || !(glm::dot(wi, ns_) > 0)) return 1.0f;
    return terminatorShadowing(terminator_, n_, ns_, wi);
  }

  const Bsdf* base_;
  vec3 n_, ns_;
  Terminator terminator_;
  bool leakGuard_;
};

// ---------------------------------------------------------------------------------------
// The BSDF of `nested` at `sp` shaded with the perturbed normal `perturbed` (unit, on the side
// of sp.n) and a frame whose s follows `tangent`, with `options` applied. Null when the
// wrapped material does not scatter.
inline const Bsdf* shadePerturbed(const Material& nested, const ShadingPoint& sp,
                                  const vec3& perturbed, const vec3& tangent,
                                  const Options& options, Arena& arena) {
  vec3 normal = perturbed;
  const float len2 = glm::dot(normal, normal);
  if (!(len2 > 0) || !std::isfinite(len2)) normal = sp.n;  // never hand NaN down

  if (options.model == Model::Microfacet)
    return mfnm::microfacetNormalBsdf(nested, sp, normal, tangent, options.tangentFacet, arena);

  const float side = sp.frontFace ? 1.0f : -1.0f;
  const vec3 n = sp.n * side, ng = sp.ng * side;
  vec3 p = normal * side;
  if (options.flipInvalid) p = flipInvalidNormal(n, p, sp.wo);
  if (options.validReflection) p = ensureValidReflection(ng, sp.wo, p);

  ShadingPoint shaded = sp;
  shaded.n = p * side;
  shaded.frame = Frame::fromNormalTangent(shaded.n, tangent);
  const Bsdf* base = nested.bsdf(shaded, arena);
  if (!base || p == n) return base;
  if (options.terminator == Terminator::None && !options.leakGuard) return base;
  return arena.make<ClassicFixBsdf>(base, n, p, options.terminator, options.leakGuard);
}

}  // namespace normalfix
}  // namespace relief

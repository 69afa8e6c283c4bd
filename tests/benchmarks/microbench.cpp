// relief_microbench: Google Benchmark micro-benchmarks of the shading hot paths, so the cost of
// each relief method can be told apart from the rest of a render (`relief bench` only gives
// whole-render figures).
//
// What it measures (items/s = lookups or shading points per second, one thread):
//  * Height/*      HeightField::eval of the flagship's heights: the tiles.png image height
//                  (OIIO TextureSystem) with a point footprint, a small magnified footprint
//                  (~0.5 texel) and a big minified, anisotropic one (2 × 16 texels: OIIO's
//                  8-probe cap); and the procedural "bumps" and "noise" fields. Image
//                  lookups take relief's in-memory fast path (textures/mip_sampler.h);
//                  *_oiio the same lookups through OIIO's TextureSystem alone.
//  * Texture/*     Texture::eval of the 3-channel normal map `--relief normal` bakes from
//                  tiles.png (the lookup the normalmap material does once per hit).
//  * Shade/*       Material::bsdf(sp, arena) — what the integrator calls at every hit — for a
//                  base material alone and wrapped by `bump` and `normalmap`, so the relative
//                  cost of each relief method shows: plane hits with the footprints above
//                  (image heights, flat normals: 4 lookups per bump), sphere hits with smooth
//                  normals (procedural heights: 5 lookups per bump).
//  * Bsdf/*        sample() and eval() of each base BSDF (diffuse, conductor, plastic,
//                  dielectric; rough, as in the scenes).
// Inputs are 4096 random shading points / directions prepared outside the timed loop and
// cycled, after one untimed pass over them (first lookups read files and fill caches); results
// go through benchmark::DoNotOptimize.
//
// Run (Release build):
//   ./build/relief_microbench                                   # everything
//   ./build/relief_microbench --benchmark_filter='Shade/'       # the relief methods
//   ./build/relief_microbench --benchmark_filter='Height/tiles' --benchmark_repetitions=5
// Baked normal maps go to the relief cache ($XDG_CACHE_HOME/relief, else ~/.cache/relief);
// the CTest smoke test (label "benchmark") points it into the build tree.
#include <benchmark/benchmark.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "scene/relief_methods.h"
#include "support/bsdf_harness.h"
#include "textures/textures.h"

namespace relief::bench {
namespace {

using nlohmann::json;
using test::Pcg32;
using test::TestScene;

constexpr int kInputs = 4096;  // a power of two: index with & (kInputs - 1)
constexpr float kTilesTexels = 256.0f;
// The flagship floor: an 8 × 8 plane with uv_scale 4, so |dP/du| = |dP/dv| = 2.
constexpr float kPlaneWorldPerUv = 2.0f;

const json kTilesHeight = {
    {"type", "image"}, {"file", "scenes/textures/tiles.png"}, {"scale", 0.06}};
const json kBumpsHeight = {{"type", "bumps"}, {"frequency", 10}, {"radius", 0.42}, {"scale", 0.07}};
const json kNoiseHeight = {{"type", "noise"}, {"frequency", 8}, {"octaves", 4}, {"scale", 0.05}};

TestScene& scene() {
  static TestScene* s = new TestScene(RELIEF_SOURCE_DIR);  // never destroyed: plugins stay loaded
  return *s;
}

enum class Footprint { Point, Small, Big };

struct Differentials {
  vec2 dx{0}, dy{0};
};

// A footprint (in UV of a 256-texel map) with a random orientation.
Differentials footprint(Footprint kind, Pcg32& rng) {
  if (kind == Footprint::Point) return {};
  const float texel = 1.0f / kTilesTexels;
  const float minor = kind == Footprint::Small ? 0.5f * texel : 2.0f * texel;
  const float major = kind == Footprint::Small ? 0.5f * texel : 16.0f * texel;
  const float a = 2.0f * kPi * rng.nextFloat();
  const vec2 axis(std::cos(a), std::sin(a));
  return {major * axis, minor * vec2(-axis.y, axis.x)};
}

struct Lookup {
  vec2 uv;
  Differentials d;
};

std::vector<Lookup> lookups(Footprint kind, uint64_t seed = 1) {
  Pcg32 rng(seed);
  std::vector<Lookup> out(kInputs);
  for (auto& l : out) l = {4.0f * rng.next2(), footprint(kind, rng)};
  return out;
}

// A hit on the flagship floor (normal +y), seen from a random direction above it.
std::vector<ShadingPoint> planePoints(Footprint kind, uint64_t seed = 2) {
  Pcg32 rng(seed);
  std::vector<ShadingPoint> out(kInputs);
  for (auto& sp : out) {
    const vec2 uv = 4.0f * rng.next2();
    sp.uv = uv;
    sp.hasUV = true;
    sp.p = vec3(kPlaneWorldPerUv * uv.x - 4.0f, 0.0f, kPlaneWorldPerUv * uv.y - 4.0f);
    sp.ng = sp.n = vec3(0, 1, 0);
    sp.dpdu = vec3(kPlaneWorldPerUv, 0, 0);
    sp.dpdv = vec3(0, 0, kPlaneWorldPerUv);
    const vec2 r = rng.next2();
    const float cosTheta = 0.1f + 0.9f * r.x, phi = 2.0f * kPi * r.y;
    const float sinTheta = std::sqrt(1.0f - cosTheta * cosTheta);
    sp.wo = vec3(sinTheta * std::cos(phi), cosTheta, sinTheta * std::sin(phi));
    const Differentials d = footprint(kind, rng);
    sp.hasDifferentials = kind != Footprint::Point;
    sp.dudx = d.dx.x, sp.dvdx = d.dx.y, sp.dudy = d.dy.x, sp.dvdy = d.dy.y;
    sp.dpdx = sp.dpdu * d.dx.x + sp.dpdv * d.dx.y;
    sp.dpdy = sp.dpdu * d.dy.x + sp.dpdv * d.dy.y;
    sp.frontFace = true;
    sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
  }
  return out;
}

// A hit on the flagship ball (radius 0.75, u around, v down from the pole) with smooth normals
// (dN/du ≠ 0: the bump takes the centre sample too) and a camera-pixel-sized footprint.
std::vector<ShadingPoint> spherePoints(uint64_t seed = 3) {
  Pcg32 rng(seed);
  const float r = 0.75f;
  std::vector<ShadingPoint> out(kInputs);
  for (auto& sp : out) {
    const vec2 uv(rng.nextFloat(), 0.05f + 0.9f * rng.nextFloat());
    const float phi = 2.0f * kPi * uv.x, theta = kPi * uv.y;
    const vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    sp.uv = uv;
    sp.hasUV = true;
    sp.p = r * n;
    sp.ng = sp.n = n;
    sp.dpdu =
        2.0f * kPi * r * vec3(-std::sin(theta) * std::sin(phi), 0, std::sin(theta) * std::cos(phi));
    sp.dpdv =
        kPi * r *
        vec3(std::cos(theta) * std::cos(phi), -std::sin(theta), std::cos(theta) * std::sin(phi));
    sp.dndu = sp.dpdu / r;
    sp.dndv = sp.dpdv / r;
    sp.wo = n;                    // roughly facing the camera
    const float pixel = 0.0095f;  // world size of a flagship pixel at the ball
    sp.hasDifferentials = true;
    sp.dudx = pixel / glm::length(sp.dpdu);
    sp.dvdy = pixel / glm::length(sp.dpdv);
    sp.dpdx = sp.dpdu * sp.dudx;
    sp.dpdy = sp.dpdv * sp.dvdy;
    sp.frontFace = true;
    sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Texture and height lookups.

void runHeightLookups(benchmark::State& state, const HeightField* h, Footprint kind);

void heightLookups(benchmark::State& state, const json& spec, Footprint kind) {
  const HeightField* h = scene().resources().height(spec, "microbench height");
  runHeightLookups(state, h, kind);
}

// The same image height through OpenImageIO's TextureSystem alone (the fast path off).
void heightLookupsOiio(benchmark::State& state, const json& spec, Footprint kind) {
  setImageFastPath(false);
  static std::vector<std::unique_ptr<HeightField>> keep;
  keep.push_back(makeHeightField(spec, 1.0f, RELIEF_SOURCE_DIR, "microbench height"));
  setImageFastPath(true);
  runHeightLookups(state, keep.back().get(), kind);
}

void runHeightLookups(benchmark::State& state, const HeightField* h, Footprint kind) {
  const auto in = lookups(kind);
  for (const Lookup& l : in) benchmark::DoNotOptimize(h->eval(l.uv, l.d.dx, l.d.dy));  // warm-up
  size_t i = 0;
  for (auto _ : state) {
    const Lookup& l = in[i++ & (kInputs - 1)];
    benchmark::DoNotOptimize(h->eval(l.uv, l.d.dx, l.d.dy));
  }
  state.SetItemsProcessed(state.iterations());
}

// The normalmap spec `--relief normal` makes for the flagship floor (map baked and cached).
json normalMapSpec(const json& heightSpec, float worldPerUv) {
  const HeightField* h = scene().resources().height(heightSpec, "microbench height");
  return normalMapSpecFromHeight(*h, json::object(), worldPerUv, "microbench");
}

void runTextureLookups(benchmark::State& state, const Texture* t, Footprint kind);

void normalMapLookups(benchmark::State& state, Footprint kind) {
  static const json spec = normalMapSpec(kTilesHeight, kPlaneWorldPerUv);
  runTextureLookups(
      state, scene().resources().texture(spec["normals"], false, "microbench normals"), kind);
}

// The same normal map through OpenImageIO's TextureSystem alone (the fast path off).
void normalMapLookupsOiio(benchmark::State& state, Footprint kind) {
  static const json spec = normalMapSpec(kTilesHeight, kPlaneWorldPerUv);
  static std::vector<std::unique_ptr<Texture>> keep;
  setImageFastPath(false);
  const std::string file = spec["normals"]["texture"].get<std::string>();
  keep.push_back(makeImageTexture(spec["normals"], false, file, "microbench normals"));
  setImageFastPath(true);
  runTextureLookups(state, keep.back().get(), kind);
}

void runTextureLookups(benchmark::State& state, const Texture* t, Footprint kind) {
  const auto in = lookups(kind);
  for (const Lookup& l : in) benchmark::DoNotOptimize(t->eval(l.uv, l.d.dx, l.d.dy));  // warm-up
  size_t i = 0;
  for (auto _ : state) {
    const Lookup& l = in[i++ & (kInputs - 1)];
    benchmark::DoNotOptimize(t->eval(l.uv, l.d.dx, l.d.dy));
  }
  state.SetItemsProcessed(state.iterations());
}

// ---------------------------------------------------------------------------------------
// Shading: Material::bsdf at a hit.

void shade(benchmark::State& state, const std::function<json()>& material,
           const std::function<std::vector<ShadingPoint>()>& points) {
  const Material& m = scene().material(material());
  const auto in = points();
  Arena arena;
  for (const ShadingPoint& sp : in) {  // warm-up: first lookups read files and build caches
    benchmark::DoNotOptimize(m.bsdf(sp, arena));
    arena.reset();
  }
  size_t i = 0;
  for (auto _ : state) {
    const Bsdf* b = m.bsdf(in[i++ & (kInputs - 1)], arena);
    benchmark::DoNotOptimize(b->shadingNormal());
    arena.reset();
  }
  state.SetItemsProcessed(state.iterations());
}

const json kDiffuse = {{"type", "diffuse"}, {"color", {0.55, 0.5, 0.42}}};
const json kPlastic = {{"type", "plastic"}, {"color", {0.15, 0.35, 0.7}}, {"roughness", 0.3}};

json bumpOf(const json& base, const json& height) {
  return {{"type", "bump"}, {"material", base}, {"height", height}};
}
json normalMapOf(const json& base, const json& height, float worldPerUv) {
  json spec = normalMapSpec(height, worldPerUv);
  spec["material"] = base;
  return spec;
}

// ---------------------------------------------------------------------------------------
// BSDF sample and eval on a flat +z frame.

struct BsdfInputs {
  std::vector<vec3> wo, wi, u;
};

BsdfInputs bsdfInputs(bool wiBothSides) {
  Pcg32 rng(4);
  BsdfInputs in;
  auto upper = [&] {
    const vec2 r = rng.next2();
    const float z = 0.05f + 0.95f * r.x, s = std::sqrt(1.0f - z * z), phi = 2.0f * kPi * r.y;
    return vec3(s * std::cos(phi), s * std::sin(phi), z);
  };
  for (int k = 0; k < kInputs; ++k) {
    in.wo.push_back(upper());
    vec3 wi = upper();
    if (wiBothSides && rng.nextFloat() < 0.5f) wi.z = -wi.z;
    in.wi.push_back(wi);
    in.u.push_back(rng.next3());
  }
  return in;
}

const Bsdf& flatBsdf(const json& spec) {
  const Material& m = scene().material(spec);
  const Bsdf* b = scene().bsdf(m, test::flatShadingPoint(vec3(0, 0, 1), vec3(0, 0, 1)));
  return *b;
}

void bsdfSample(benchmark::State& state, const json& spec, bool transmits) {
  const Bsdf& b = flatBsdf(spec);
  const BsdfInputs in = bsdfInputs(transmits);
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ & (kInputs - 1);
    BsdfSample s;
    benchmark::DoNotOptimize(b.sample(in.wo[k], in.u[k], &s));
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations());
}

void bsdfEval(benchmark::State& state, const json& spec, bool transmits) {
  const Bsdf& b = flatBsdf(spec);
  const BsdfInputs in = bsdfInputs(transmits);
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ & (kInputs - 1);
    benchmark::DoNotOptimize(b.eval(in.wo[k], in.wi[k]));
  }
  state.SetItemsProcessed(state.iterations());
}

void registerAll() {
  using benchmark::RegisterBenchmark;
  // Height fields.
  RegisterBenchmark("Height/tiles_point", heightLookups, kTilesHeight, Footprint::Point);
  RegisterBenchmark("Height/tiles_small", heightLookups, kTilesHeight, Footprint::Small);
  RegisterBenchmark("Height/tiles_big", heightLookups, kTilesHeight, Footprint::Big);
  RegisterBenchmark("Height/tiles_point_oiio", heightLookupsOiio, kTilesHeight, Footprint::Point);
  RegisterBenchmark("Height/tiles_small_oiio", heightLookupsOiio, kTilesHeight, Footprint::Small);
  RegisterBenchmark("Height/tiles_big_oiio", heightLookupsOiio, kTilesHeight, Footprint::Big);
  RegisterBenchmark("Height/bumps", heightLookups, kBumpsHeight, Footprint::Small);
  RegisterBenchmark("Height/noise", heightLookups, kNoiseHeight, Footprint::Small);
  // The baked normal map.
  RegisterBenchmark("Texture/normalmap_point", normalMapLookups, Footprint::Point);
  RegisterBenchmark("Texture/normalmap_small", normalMapLookups, Footprint::Small);
  RegisterBenchmark("Texture/normalmap_big", normalMapLookups, Footprint::Big);
  RegisterBenchmark("Texture/normalmap_point_oiio", normalMapLookupsOiio, Footprint::Point);
  RegisterBenchmark("Texture/normalmap_small_oiio", normalMapLookupsOiio, Footprint::Small);
  RegisterBenchmark("Texture/normalmap_big_oiio", normalMapLookupsOiio, Footprint::Big);

  // Relief methods over a diffuse base on the floor, and over plastic on the ball.
  struct Plane {
    const char* name;
    Footprint kind;
  };
  for (const Plane p : {Plane{"small", Footprint::Small}, Plane{"big", Footprint::Big}}) {
    const Footprint kind = p.kind;
    auto points = [kind] { return planePoints(kind); };
    const std::string s = p.name;
    RegisterBenchmark(("Shade/plane_" + s + "/diffuse").c_str(), shade, [] { return kDiffuse; },
                      points);
    RegisterBenchmark(("Shade/plane_" + s + "/bump_tiles").c_str(), shade,
                      [] { return bumpOf(kDiffuse, kTilesHeight); }, points);
    RegisterBenchmark(("Shade/plane_" + s + "/bump_tiles_filtered").c_str(), shade,
                      [] {
                        json spec = bumpOf(kDiffuse, kTilesHeight);
                        spec["derivatives"] =
                            "filtered";  // one lookup: the filtered lookup's own derivative
                        return spec;
                      },
                      points);
    RegisterBenchmark(("Shade/plane_" + s + "/bump_noise").c_str(), shade,
                      [] { return bumpOf(kDiffuse, kNoiseHeight); }, points);
    RegisterBenchmark(("Shade/plane_" + s + "/normalmap_tiles").c_str(), shade,
                      [] { return normalMapOf(kDiffuse, kTilesHeight, kPlaneWorldPerUv); }, points);
  }
  const float sphereWorldPerUv = std::sqrt(4.0f * kPi * 0.75f * 0.75f);  // sqrt(area / 1)
  RegisterBenchmark(
      "Shade/sphere/diffuse", shade, [] { return kDiffuse; }, [] { return spherePoints(); });
  RegisterBenchmark(
      "Shade/sphere/plastic", shade, [] { return kPlastic; }, [] { return spherePoints(); });
  RegisterBenchmark(
      "Shade/sphere/bump_bumps_diffuse", shade, [] { return bumpOf(kDiffuse, kBumpsHeight); },
      [] { return spherePoints(); });
  RegisterBenchmark(
      "Shade/sphere/bump_bumps_plastic", shade, [] { return bumpOf(kPlastic, kBumpsHeight); },
      [] { return spherePoints(); });
  RegisterBenchmark(
      "Shade/sphere/bump_noise_diffuse", shade, [] { return bumpOf(kDiffuse, kNoiseHeight); },
      [] { return spherePoints(); });
  RegisterBenchmark(
      "Shade/sphere/normalmap_bumps_plastic", shade,
      [=] { return normalMapOf(kPlastic, kBumpsHeight, sphereWorldPerUv); },
      [] { return spherePoints(); });

  // BSDFs.
  struct Named {
    const char* name;
    json spec;
    bool transmits;
  };
  const Named bsdfs[] = {
      {"diffuse", kDiffuse, false},
      {"conductor", {{"type", "conductor"}, {"material", "Au"}, {"roughness", 0.3}}, false},
      {"plastic", kPlastic, false},
      {"dielectric", {{"type", "dielectric"}, {"ior", 1.5}, {"roughness", 0.2}}, true},
  };
  for (const Named& b : bsdfs) {
    RegisterBenchmark((std::string("Bsdf/sample/") + b.name).c_str(), bsdfSample, b.spec,
                      b.transmits);
    RegisterBenchmark((std::string("Bsdf/eval/") + b.name).c_str(), bsdfEval, b.spec, b.transmits);
  }
}

}  // namespace
}  // namespace relief::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  relief::bench::registerAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

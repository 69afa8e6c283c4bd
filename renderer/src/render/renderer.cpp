#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <stdexcept>

#include "core/error.h"
#include "core/progress.h"
#include "core/sampler.h"
#include "core/stop.h"

namespace relief {

namespace {

constexpr int kTileSize = 16;

// Filter importance sampling: each sample lands at an offset drawn from the filter, with
// weight 1, so a pixel never needs its neighbours' samples (determinism, no locks).
glm::vec2 filterOffset(const RenderSettings& s, const glm::vec2& u) {
  if (s.filter == "box") return u;
  // Gaussian, sigma = radius / 3, truncated to a disc of `radius` pixels: invert the
  // truncated radial CDF exactly.
  // With sigma = radius / 3 the truncated mass is 1 − e^{−4.5}, a constant.
  const float radius = s.filterRadius, sigma = radius / 3.0f;
  constexpr float tail = 0.98889100346175773f;
  const float r = sigma * std::sqrt(-2.0f * std::log(1.0f - u.x * tail));
  const float phi = 2 * kPi * u.y;
  return glm::vec2(0.5f) + r * glm::vec2(std::cos(phi), std::sin(phi));
}

}  // namespace

std::string outOfMemoryMessage(const Scene& scene) {
  const RenderSettings& s = scene.render;
  std::string msg = scene.path + ": out of memory building the scene's geometry and BVH (" +
                    std::to_string(scene.triangleCount()) + " triangles before dicing)";
  if (reliefDicesGeometry(s.relief)) {
    const bool hybrid = s.relief == ReliefMethod::Hybrid;  // auto dices at dicing_rate
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", double(hybrid ? s.hybridDicingRate : s.dicingRate));
    msg += std::string(" while dicing for ") + reliefMethodName(s.relief) + " at " + rate +
           " px per edge: raise " + (hybrid ? "render.hybrid_dicing_rate" : "render.dicing_rate") +
           " (or --dicing-rate) or lower render.dicing_max_triangles (now " +
           std::to_string(s.dicingMaxTriangles) + ")";
  } else {
    msg += ": use a smaller model or a machine with more memory";
  }
  return msg;
}

Camera makeCamera(const Scene& scene) {
  const auto& c = scene.camera;
  const auto& r = scene.render;
  if (c.toWorld) return Camera(*c.toWorld, c.fovY, r.width, r.height);
  return Camera::lookAt(c.position, c.lookAt, c.up, c.fovY, r.width, r.height);
}

Renderer::Renderer(const Scene& scene, const RenderOptions& options)
    : scene_(scene), options_(options) {
  const auto start = std::chrono::steady_clock::now();
  // Texture memory counts what this render reads (dicing included), not the loader's reads.
  if (scene.resources) scene.resources->forgetTextureReads();
  camera_ = makeCamera(scene);
  // Dicing and Embree's build run on TBB too: with the render's thread count.
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  try {
    tbb::task_arena(threads).execute([&] {
      geometry_ = std::make_unique<SceneGeometry>(scene, camera_, &dicing_);
      throwIfStopRequested("setting up the scene");
      lights_ = std::make_unique<LightSet>(scene, *geometry_);
      accel_ = std::make_unique<EmbreeAccel>(*geometry_, options.accel);
    });
  } catch (const std::bad_alloc&) {
    // The settings ask for more memory than this machine gives: say which ones (exit 2).
    throw InputError(outOfMemoryMessage(scene));
  }
  context_ = std::make_unique<RenderContext>(
      RenderContext{scene, *geometry_, *accel_, *lights_, camera_.pixelSpread()});
  integrator_ = makeIntegrator(scene.render.integrator, *context_);
  setupSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Renderer::~Renderer() = default;

MemoryAccount Renderer::memory() const {
  MemoryAccount m;
  m.geometry = geometry_->meshBytes();
  m.embree = accel_->bytes();
  m.embreePeak = accel_->peakBytes();
  m.dicingPeak = dicing_.peakBytes;
  m.textures = scene_.resources ? scene_.resources->textureBytes() : 0;
  return m;
}

// Tiles start at the rect's corner: where the tile edges fall does not change a pixel.
template <class PerPixel>
void Renderer::forEachTile(const char* label, const PixelRect& rect, PerPixel&& perPixel) {
  const int w = rect.width(), h = rect.height();
  const int tilesX = (w + kTileSize - 1) / kTileSize, tilesY = (h + kTileSize - 1) / kTileSize;
  const int threads =
      options_.threads > 0 ? options_.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  Progress progress(label, uint64_t(tilesX) * tilesY, options_.quiet);
  // With a cancel flag the caller takes the tiles done as a partial image; without one a stop
  // request ends the render with Interrupted.
  const std::atomic<bool>& stop = options_.cancel ? *options_.cancel : stopFlag();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY, 1),
                      [&](const tbb::blocked_range<int>& range) {
                        for (int tile = range.begin(); tile != range.end(); ++tile) {
                          if (stop.load(std::memory_order_relaxed)) return;
                          const int tx = tile % tilesX, ty = tile / tilesX;
                          const int x0 = rect.x0 + tx * kTileSize, y0 = rect.y0 + ty * kTileSize;
                          const int x1 = std::min(rect.x1, x0 + kTileSize),
                                    y1 = std::min(rect.y1, y0 + kTileSize);
                          try {
                            for (int y = y0; y < y1; ++y)
                              for (int x = x0; x < x1; ++x) perPixel(x, y);
                          } catch (const Interrupted&) {
                            // A texture's first use (its MIP levels) polls the flag too.
                            if (!options_.cancel) throw;
                            return;
                          }
                          progress.advance();
                        }
                      });
  });
  progress.finish();
  if (!options_.cancel) throwIfStopRequested("rendering");
}

Image Renderer::render(RenderStats* stats) {
  const auto& settings = scene_.render;
  const PixelRect frame{0, 0, settings.width, settings.height};
  const PixelRect rect = options_.crop.empty() ? frame : options_.crop;
  const int sampleEnd = options_.sampleEnd > 0 ? options_.sampleEnd : settings.spp;
  const bool part = !(rect == frame) || options_.sampleBegin != 0 || sampleEnd != settings.spp;
  if (!frame.contains(rect) || options_.sampleBegin < 0 || options_.sampleBegin >= sampleEnd ||
      sampleEnd > settings.spp)
    throw std::invalid_argument("Renderer: crop or sample range outside the render");
  Film film(rect.width(), rect.height());
  tbb::enumerable_thread_specific<Arena> arenas;
  tbb::enumerable_thread_specific<RayCounts> counts;
  accel_->setRecording(recording_);  // the integrator's rays only (relief bench)
  struct StopRecording {             // also when the render throws
    EmbreeAccel& accel;
    ~StopRecording() { accel.setRecording(nullptr); }
  } stopRecording{*accel_};
  const auto start = std::chrono::steady_clock::now();
  forEachTile("render", rect, [&](int x, int y) {
    Arena& arena = arenas.local();
    RayCounts& c = counts.local();
    // Welford in double, as in a whole render: a part's mean and M2 are those of its samples.
    for (int i = options_.sampleBegin; i < sampleEnd; ++i) {
      Sampler sampler(uint32_t(x), uint32_t(y), uint32_t(i), settings.seed);
      const glm::vec2 offset = filterOffset(settings, sampler.get2D(dims::kPixel));
      const Ray ray = camera_.generate(float(x) + offset.x, float(y) + offset.y);
      film.add(x - rect.x0, y - rect.y0, integrator_->Li(ray, sampler, arena, c));
      arena.reset();
    }
  });
  const double renderSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  accel_->setRecording(nullptr);  // the surface channels' rays are not the integrator's
  Image image = film.finish(part);
  // Not in render_s: one untimed ray per pixel, the same for every method.
  addSurfaceChannels(rect, &image);
  if (!(rect == frame)) {
    image.originX = rect.x0;
    image.originY = rect.y0;
    image.fullWidth = frame.width();
    image.fullHeight = frame.height();
  }
  if (stats) {
    stats->renderSeconds = renderSeconds;
    stats->bvhSeconds = accel_->buildSeconds();
    stats->setupSeconds = setupSeconds_;
    stats->dicing = dicing_;
    stats->triangles = geometry_->triangleCount();
    stats->rays = RayCounts{};
    for (const auto& c : counts) {
      stats->rays.camera += c.camera;
      stats->rays.shadow += c.shadow;
      stats->rays.bounce += c.bounce;
      stats->rays.nonFinite += c.nonFinite;
    }
    stats->spp = sampleEnd - options_.sampleBegin;
    stats->partial = options_.cancel && options_.cancel->load();
  }
  if (options_.cancel && options_.cancel->load()) image.metadata["relief:partial"] = "1";
  return image;
}

void Renderer::addSurfaceChannels(const PixelRect& rect, Image* image) const {
  const size_t oldChannels = image->channels.size(), nc = oldChannels + kSurfaceChannels.size();
  const size_t npix = size_t(rect.width()) * rect.height();
  std::vector<float> pixels(npix * nc, 0.0f);
  for (size_t i = 0; i < npix; ++i)
    std::copy_n(&image->pixels[i * oldChannels], oldChannels, &pixels[i * nc]);
  const int threads =
      options_.threads > 0 ? options_.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(rect.y0, rect.y1, [&](int y) {
      for (int x = rect.x0; x < rect.x1; ++x) {
        float* out = &pixels[(size_t(y - rect.y0) * rect.width() + (x - rect.x0)) * nc];
        const SurfaceSample s = surfaceAt(x, y);
        out[oldChannels + 0] = float(s.id);
        out[oldChannels + 1] = s.uv.x;
        out[oldChannels + 2] = s.uv.y;
        out[oldChannels + 3] = s.footprint;
      }
    });
  });
  image->pixels = std::move(pixels);
  image->channels.insert(image->channels.end(), kSurfaceChannels.begin(), kSurfaceChannels.end());
}

SurfaceSample Renderer::surfaceAt(int x, int y) const {
  SurfaceSample s;
  const Ray ray = camera_.generate(float(x) + 0.5f, float(y) + 0.5f);
  Hit hit;
  if (!accel_->intersect(ray, &hit, RayKind::Camera)) return s;
  ShadingPoint sp;
  geometry_->shadingPoint(hit, ray, &sp);
  s.id = geometry_->records()[hit.record].objectId + 1;
  if (sp.hasUV) s.uv = sp.uv;
  if (sp.hasUV && sp.hasDifferentials)
    s.footprint = std::max(glm::length(sp.duvdx()), glm::length(sp.duvdy()));
  return s;
}

double Renderer::rawCameraRays(int spp, uint64_t* rays) {
  const auto& settings = scene_.render;
  tbb::enumerable_thread_specific<uint64_t> hits(0);
  const auto start = std::chrono::steady_clock::now();
  // The same pixels and tile order as a render, but rays made as cheaply as possible (a
  // hashed jitter, not the Sobol sampler), so the figure is Embree's, not ours.
  forEachTile("raw embree", {0, 0, settings.width, settings.height}, [&](int x, int y) {
    uint64_t& n = hits.local();
    for (int i = 0; i < spp; ++i) {
      const uint32_t h = hashCombine(hashCombine(uint32_t(x), uint32_t(y)), uint32_t(i));
      const float jx = float(h & 0xffffu) * (1.0f / 65536.0f),
                  jy = float(h >> 16) * (1.0f / 65536.0f);
      const Ray ray = camera_.generate(float(x) + jx, float(y) + jy);
      Hit hit;
      n += accel_->intersect(ray, &hit, RayKind::Camera) ? 1 : 0;  // keep the result alive
    }
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  *rays = uint64_t(settings.width) * settings.height * spp;
  return seconds;
}

}  // namespace relief

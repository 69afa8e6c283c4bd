// Renders a scene: builds the geometry, lights and Embree scene once, then renders tiles in
// parallel with TBB. Deterministic: a pixel's samples depend only on (pixel, index, seed).
#pragma once
#include <algorithm>
#include <atomic>
#include <memory>

#include "accel/embree_accel.h"
#include "geometry/scene_geometry.h"
#include "render/camera.h"
#include "render/film.h"
#include "render/integrator.h"
#include "render/lights.h"
#include "scene/scene.h"

namespace relief {

struct RenderOptions {
  int threads = 0;  // 0 = all cores
  bool quiet = false;
  const std::atomic<bool>* cancel = nullptr;  // set by signal handlers: stop after current tiles
  AccelOptions accel;
  // One part of a render, for `relief merge`: only the pixels of `crop` (full-frame
  // coordinates; empty = the whole frame) and sample indices [sampleBegin, sampleEnd) of each
  // (sampleEnd 0 = the scene's spp). Every pixel value is the one a whole render gives.
  PixelRect crop;
  int sampleBegin = 0, sampleEnd = 0;
};

struct RenderStats {
  double renderSeconds = 0, bvhSeconds = 0, setupSeconds = 0;
  DicingStats dicing;
  RayCounts rays;
  size_t triangles = 0;
  bool partial = false;
  int spp = 0;
};

// What one render keeps in memory, part by part; peak_memory_bytes in --stats and
// compare.json is peak(). Over the parts counted here, an upper bound of their peak across
// the render's phases: dicing (the meshes as they grow and the dicer's tables), the BVH build
// (the meshes and Embree at its most, its build's temporary arrays included; the dicing tables
// are freed before it) and rendering (the meshes, Embree's BVH and the textures). Not counted:
// the film, lights and environment maps, the scene's base meshes, spare vector capacity — the
// process's peak RSS (process_peak_rss_bytes) is larger.
struct MemoryAccount {
  size_t geometry = 0;    // vertex and index arrays of the traced meshes (diced ones included)
  size_t embree = 0;      // Embree's BVH and buffers after the build (its memory monitor)
  size_t embreePeak = 0;  // the most Embree held at once (during the build)
  size_t dicingPeak = 0;  // dicing's temporary tables at their peak; 0 without dicing
  size_t textures = 0;    // image files the render read (SceneResources::textureBytes)
  // The meshes with the larger of dicing's and Embree's peaks: what displacement costs.
  size_t geometryPeak() const { return geometry + std::max({dicingPeak, embreePeak, embree}); }
  size_t peak() const { return geometryPeak() + textures; }
};

class Renderer {
 public:
  Renderer(const Scene& scene, const RenderOptions& options);
  ~Renderer();

  // The frame, or for a part the crop (Image::originX/originY in the frame) with the extra channel
  // N.length (see Film::finish). Throws std::invalid_argument for a crop or sample range
  // outside the render (the CLI checks them first, with messages).
  Image render(RenderStats* stats);
  // What the centre of pixel (x, y) sees (film.h, SurfaceSample).
  SurfaceSample surfaceAt(int x, int y) const;
  // Raw Embree throughput: one rtcIntersect1 per camera sample, no shading (for bench).
  double rawCameraRays(int spp, uint64_t* rays);
  // While set, render() records every ray its integrator casts (bench's embree_share), and
  // replaySeconds traces them again through Embree alone on the render's threads.
  void setRayRecording(RayRecording* recording) { recording_ = recording; }
  double replaySeconds(const RayRecording& recording) const {
    return accel_->replaySeconds(recording.all(), options_.threads);
  }

  const Camera& camera() const { return camera_; }
  const SceneGeometry& geometry() const { return *geometry_; }
  double bvhSeconds() const { return accel_->buildSeconds(); }
  double setupSeconds() const { return setupSeconds_; }  // geometry, dicing, BVH, lights
  const DicingStats& dicingStats() const { return dicing_; }
  // Memory of the traced scene: mesh arrays plus Embree's BVH and buffers.
  size_t sceneBytes() const { return geometry_->meshBytes() + accel_->bytes(); }
  // Everything the render keeps; textures count the files read so far (call after render).
  MemoryAccount memory() const;

 private:
  // Appends the kSurfaceChannels of every pixel of `rect` to `image` (the film of `rect`).
  void addSurfaceChannels(const PixelRect& rect, Image* image) const;
  template <class PerPixel>
  void forEachTile(const char* label, const PixelRect& rect, PerPixel&& perPixel);

  const Scene& scene_;
  RenderOptions options_;
  Camera camera_;
  std::unique_ptr<SceneGeometry> geometry_;
  std::unique_ptr<LightSet> lights_;
  std::unique_ptr<EmbreeAccel> accel_;
  std::unique_ptr<RenderContext> context_;
  std::unique_ptr<Integrator> integrator_;
  double setupSeconds_ = 0;
  DicingStats dicing_;
  RayRecording* recording_ = nullptr;
};

Camera makeCamera(const Scene& scene);

}  // namespace relief

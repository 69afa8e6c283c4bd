// The only place that talks to Embree: builds one device and one scene per render from
// SceneGeometry, and answers closest-hit and occlusion queries.
#pragma once
#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "core/ray.h"
#include "geometry/scene_geometry.h"

namespace relief {

// Camera rays also pass through the back faces of single-sided meshes (glTF doubleSided
// false); every other ray sees both sides, or a path tracer would leak light through them.
enum class RayKind : uint8_t { Camera, Secondary };

struct AccelOptions {
  // Embree device config. "isa=avx2" measured faster than the AVX-512 default on dense
  // meshes on the reference machine; RELIEF_EMBREE_CONFIG overrides.
  std::string deviceConfig = "isa=avx2";
  // From this many triangles up, Embree's compact triangle BVH (its tri_accel setting,
  // unless the config names one): quantised 8-wide nodes over triangles stored as indices
  // into the mesh's own vertex buffer. On the flagship diced at rate 1 (2.27 M triangles)
  // it holds 31 bytes per triangle where Embree's default (bvh8.triangle4v: full-precision
  // nodes, vertices copied into the leaves) holds 68, builds 15% faster, traces 12% slower
  // and gives the same pixels. Below, the default: there time matters more than memory.
  size_t compactFromTriangles = size_t(1) << 20;
  std::string compactBvh = "qbvh8.triangle4i";
  // Robust traversal: without it rays slip between the triangles of dense meshes.
  bool robust = true;
};

// Every query cast while attached to an EmbreeAccel, to be replayed through Embree alone
// (relief bench's embree_share: what share of a render's time is Embree's). Per-thread
// buffers, so recording takes no lock on the render's hot path.
class RayRecording {
 public:
  struct Query {
    glm::vec3 o;
    float tMin;
    glm::vec3 d;
    float tMax;
    bool occlusion;  // rtcOccluded1 (shadow rays) rather than rtcIntersect1
    RayKind kind = RayKind::Secondary;
  };
  void add(const Query& q) { perThread_.local().push_back(q); }
  std::vector<Query> all() const;  // every thread's queries, one thread after another

 private:
  tbb::enumerable_thread_specific<std::vector<Query>> perThread_;
};

class EmbreeAccel {
 public:
  EmbreeAccel(const SceneGeometry& geometry, const AccelOptions& options = {});
  ~EmbreeAccel();
  EmbreeAccel(const EmbreeAccel&) = delete;
  EmbreeAccel& operator=(const EmbreeAccel&) = delete;

  // Meshes that cut out (MeshAlpha) or are single-sided have Embree filter callbacks that drop
  // the hits they let through; other meshes have none, and pay nothing. A BLEND surface's
  // choice is a hash of the ray and the primitive: the same ray always makes the same one.
  bool intersect(const Ray& ray, Hit* hit, RayKind kind = RayKind::Secondary) const;
  bool occluded(const glm::vec3& o, const glm::vec3& d, float tMin, float tMax) const;

  // While set, every intersect/occluded call is also added to `recording` (null: stop).
  void setRecording(RayRecording* recording) { recording_ = recording; }
  // Seconds to trace `queries` again through Embree alone, on `threads` threads (0 = all),
  // as the render traced them (one rtcIntersect1/rtcOccluded1 per query).
  double replaySeconds(const std::vector<RayRecording::Query>& queries, int threads) const;

  double buildSeconds() const { return buildSeconds_; }
  // Bytes Embree holds for this scene (BVH and buffers), from its memory monitor.
  size_t bytes() const { return size_t(std::max<int64_t>(0, bytes_.load())); }
  // The most Embree held at once, its build's temporary arrays included (they are freed
  // when the build ends, but the process had to hold them).
  size_t peakBytes() const { return size_t(std::max<int64_t>(0, peak_.load())); }
  RTCScene handle() const { return scene_; }

 private:
  void releaseAll();
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<RTCScene> prototypes_;
  double buildSeconds_ = 0;
  std::atomic<int64_t> bytes_{0}, peak_{0};
  RayRecording* recording_ = nullptr;
};

}  // namespace relief

#include "accel/embree_accel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <stdexcept>

#include "core/error.h"
#include "core/sampler.h"  // hashCombine
#include "core/stop.h"
#include "scene/mesh_alpha.h"

namespace relief {

namespace {

void errorCallback(void*, RTCError code, const char* message) {
  if (code == RTC_ERROR_CANCELLED) return;  // our progress monitor asked (a stop request)
  warnOnce(std::string("Embree error ") + std::to_string(int(code)) + ": " +
           (message ? message : ""));
}

// What every query hands Embree: filters read the ray's kind and hash through it.
struct TraceContext {
  RTCIntersectContext embree;  // first, so Embree's context pointer is this one's
  RayKind kind = RayKind::Secondary;
  uint32_t rayHash = 0;
};

uint32_t floatBits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

TraceContext traceContext(const glm::vec3& o, const glm::vec3& d, RayKind kind) {
  TraceContext c;
  rtcInitIntersectContext(&c.embree);
  c.kind = kind;
  uint32_t h = 0x2c1b3c6du;
  for (float f : {o.x, o.y, o.z, d.x, d.y, d.z}) h = hashCombine(h, floatBits(f));
  c.rayHash = h;
  return c;
}

// Drops the hits a mesh lets through: back faces for camera rays on single-sided meshes,
// and cut-out texels (MeshAlpha). The ray and the mesh are in the same space (an instance's
// object space for prototypes), so the facing test is the mesh's own winding.
void filterHits(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const TraceContext*>(args->context);
  const Mesh& mesh = *static_cast<const Mesh*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
    if (context->kind == RayKind::Camera && !mesh.doubleSided) {
      const uint32_t* v = &mesh.indices[3 * size_t(prim)];
      const glm::vec3 p0 = mesh.positions[v[0]];
      const glm::vec3 n = glm::cross(mesh.positions[v[1]] - p0, mesh.positions[v[2]] - p0);
      const glm::vec3 d(RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                        RTCRayN_dir_z(args->ray, args->N, i));
      if (glm::dot(d, n) > 0) {
        args->valid[i] = 0;
        continue;
      }
    }
    if (!mesh.alpha.cutsOut()) continue;
    const uint32_t h = hashCombine(
        hashCombine(hashCombine(context->rayHash, RTCHitN_instID(args->hit, args->N, i, 0)),
                    RTCHitN_geomID(args->hit, args->N, i)),
        prim);
    const float u = float(h >> 8) * (1.0f / 16777216.0f);  // [0, 1) from 24 bits
    if (!keepsHit(mesh, prim, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i),
                  u))
      args->valid[i] = 0;
  }
}

// Only meshes that need them get filters: Embree calls none for the others.
void attachFilters(RTCGeometry g, const Mesh& mesh) {
  if (!mesh.alpha.cutsOut() && mesh.doubleSided) return;
  rtcSetGeometryUserData(g, const_cast<Mesh*>(&mesh));
  rtcSetGeometryIntersectFilterFunction(g, filterHits);
  // Shadow rays see both sides: only a cut-out needs their filter.
  if (mesh.alpha.cutsOut()) rtcSetGeometryOccludedFilterFunction(g, filterHits);
}

RTCGeometry makeTriangles(RTCDevice device, const Mesh& mesh) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "positions are packed float3");
  if (mesh.positions.capacity() > mesh.positions.size()) {
    // Shared, so the vertices and indices are held once: the mesh outlives the scene and
    // stays unchanged, and Embree's 16-byte loads of the last vertex read into its spare
    // capacity (SceneGeometry leaves one element; other meshes are copied).
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                               mesh.positions.data(), 0, sizeof(glm::vec3), mesh.positions.size());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(),
                               0, 3 * sizeof(uint32_t), mesh.triangleCount());
  } else {
    // Copied into Embree-owned buffers, which Embree pads as its SIMD loads need.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      v[3 * i] = mesh.positions[i].x;
      v[3 * i + 1] = mesh.positions[i].y;
      v[3 * i + 2] = mesh.positions[i].z;
    }
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangleCount()));
    std::copy(mesh.indices.begin(), mesh.indices.end(), idx);
  }
  attachFilters(g, mesh);
  rtcCommitGeometry(g);
  return g;
}

}  // namespace

EmbreeAccel::EmbreeAccel(const SceneGeometry& geometry, const AccelOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string config = options.deviceConfig;
  if (const char* env = std::getenv("RELIEF_EMBREE_CONFIG")) config = env;
  if (geometry.triangleCount() >= options.compactFromTriangles && !options.compactBvh.empty() &&
      config.find("tri_accel") == std::string::npos)
    config += (config.empty() ? "tri_accel=" : ",tri_accel=") + options.compactBvh;
  device_ = rtcNewDevice(config.c_str());
  if (!device_)
    throw std::runtime_error("cannot create an Embree device with config '" + config + "'");
  rtcSetDeviceErrorFunction(device_, errorCallback, nullptr);
  if (!rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED))
    warnOnce(
        "this Embree was built without filter functions: alpha cut-outs render opaque and "
        "single-sided meshes show their back faces");
  rtcSetDeviceMemoryMonitorFunction(
      device_,
      [](void* user, ssize_t bytes, bool) {
        auto* self = static_cast<EmbreeAccel*>(user);
        const int64_t now = self->bytes_.fetch_add(int64_t(bytes)) + int64_t(bytes);
        for (int64_t peak = self->peak_.load(); now > peak;)
          if (self->peak_.compare_exchange_weak(peak, now)) break;
        return true;
      },
      this);
  const RTCSceneFlags flags = options.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE;

  // A stop request cancels a build: the monitor's false makes rtcCommitScene return early,
  // with RTC_ERROR_CANCELLED; the constructor then frees what it made and throws Interrupted.
  const RTCProgressMonitorFunction monitor = [](void*, double) { return !stopRequested(); };
  auto commit = [&](RTCScene s) {
    rtcSetSceneProgressMonitorFunction(s, monitor, nullptr);
    rtcCommitScene(s);
    // Other errors were reported by errorCallback, as before. Embree reports running out of
    // memory through that callback only: make it the bad_alloc the renderer turns into a
    // message naming the settings to change.
    const RTCError error = rtcGetDeviceError(device_);
    // Only a build the monitor cancelled stops here (a stop after its last call is caught by
    // the next phase's poll), so tests/accel/stop_test.cpp shows the monitor itself works.
    if (error == RTC_ERROR_CANCELLED) {
      releaseAll();
      throw Interrupted("while building the BVH");
    }
    if (error == RTC_ERROR_OUT_OF_MEMORY) {
      releaseAll();
      throw std::bad_alloc();
    }
  };

  std::map<const Mesh*, RTCScene> prototypeScene;
  for (const Mesh* mesh : geometry.prototypes()) {
    RTCScene s = rtcNewScene(device_);
    prototypes_.push_back(s);
    rtcSetSceneFlags(s, flags);
    RTCGeometry g = makeTriangles(device_, *mesh);
    rtcAttachGeometryByID(s, g, 0);
    rtcReleaseGeometry(g);
    commit(s);
    prototypeScene[mesh] = s;
  }

  scene_ = rtcNewScene(device_);
  rtcSetSceneFlags(scene_, flags);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  const auto& records = geometry.records();
  for (uint32_t id = 0; id < records.size(); ++id) {
    const GeometryRecord& r = records[id];
    RTCGeometry g = nullptr;
    if (r.kind == GeometryRecord::Kind::Sphere) {
      g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
          g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
      v[0] = r.centre.x;
      v[1] = r.centre.y;
      v[2] = r.centre.z;
      v[3] = r.radius;
      rtcCommitGeometry(g);
    } else if (r.instanced) {
      g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(g, prototypeScene.at(r.mesh));
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &r.toWorld[0][0]);
      rtcCommitGeometry(g);
    } else {
      g = makeTriangles(device_, *r.mesh);
    }
    rtcAttachGeometryByID(scene_, g, id);
    rtcReleaseGeometry(g);
  }
  commit(scene_);
  buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

EmbreeAccel::~EmbreeAccel() {
  releaseAll();
}

void EmbreeAccel::releaseAll() {
  if (scene_) rtcReleaseScene(scene_);
  for (RTCScene s : prototypes_) rtcReleaseScene(s);
  if (device_) rtcReleaseDevice(device_);
  scene_ = nullptr;
  prototypes_.clear();
  device_ = nullptr;
}

namespace {

RTCRay embreeRay(const glm::vec3& o, const glm::vec3& d, float tMin, float tMax) {
  RTCRay r;
  r.org_x = o.x, r.org_y = o.y, r.org_z = o.z;
  r.dir_x = d.x, r.dir_y = d.y, r.dir_z = d.z;
  r.tnear = tMin;
  r.tfar = tMax;
  r.time = 0;
  r.mask = 0xffffffffu;
  r.id = 0;
  r.flags = 0;
  return r;
}

// Closest hit of `ray` (set up by embreeRay) in `scene`: false when it escapes.
bool closestHit(RTCScene scene, RTCIntersectContext* context, RTCRayHit* rh) {
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, context, rh);
  return rh->hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

// Is anything between tnear and tfar? Embree sets tfar = -inf on a hit.
bool anyHit(RTCScene scene, RTCIntersectContext* context, RTCRay* r) {
  rtcOccluded1(scene, context, r);
  return r->tfar < 0;
}

}  // namespace

bool EmbreeAccel::intersect(const Ray& ray, Hit* hit, RayKind kind) const {
  if (recording_) recording_->add({ray.o, ray.tMin, ray.d, ray.tMax, false, kind});
  TraceContext context = traceContext(ray.o, ray.d, kind);
  RTCRayHit rh;
  rh.ray = embreeRay(ray.o, ray.d, ray.tMin, ray.tMax);
  if (!closestHit(scene_, &context.embree, &rh)) return false;
  hit->t = rh.ray.tfar;
  hit->record = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0] : rh.hit.geomID;
  hit->prim = rh.hit.primID;
  hit->b1 = rh.hit.u;
  hit->b2 = rh.hit.v;
  return true;
}

bool EmbreeAccel::occluded(const glm::vec3& o, const glm::vec3& d, float tMin, float tMax) const {
  if (recording_) recording_->add({o, tMin, d, tMax, true});
  TraceContext context = traceContext(o, d, RayKind::Secondary);
  RTCRay r = embreeRay(o, d, tMin, tMax);
  return anyHit(scene_, &context.embree, &r);
}

std::vector<RayRecording::Query> RayRecording::all() const {
  std::vector<Query> out;
  for (const auto& queries : perThread_) out.insert(out.end(), queries.begin(), queries.end());
  return out;
}

double EmbreeAccel::replaySeconds(const std::vector<RayRecording::Query>& queries,
                                  int threads) const {
  std::atomic<uint64_t> hits{0};
  const auto start = std::chrono::steady_clock::now();
  tbb::task_arena arena(threads > 0 ? threads : tbb::this_task_arena::max_concurrency());
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, queries.size(), 4096),
                      [&](const tbb::blocked_range<size_t>& range) {
                        uint64_t n = 0;
                        for (size_t i = range.begin(); i != range.end(); ++i) {
                          const RayRecording::Query& q = queries[i];
                          // As the render traced it: its filters see the same context.
                          TraceContext context = traceContext(q.o, q.d, q.kind);
                          RTCRayHit rh;
                          rh.ray = embreeRay(q.o, q.d, q.tMin, q.tMax);
                          n += q.occlusion ? anyHit(scene_, &context.embree, &rh.ray)
                                           : closestHit(scene_, &context.embree, &rh);
                        }
                        hits += n;  // keeps the queries' results alive
                      });
  });
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace relief

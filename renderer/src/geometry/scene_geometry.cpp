#include "geometry/scene_geometry.h"

#include <chrono>
#include <limits>
#include <map>

#include "core/error.h"
#include "displacement/parallax_predictor.h"
#include "scene/surface.h"

namespace relief {

namespace {

// One spare element after the last position: Embree then traces the mesh's own arrays
// (its 16-byte loads of the last vertex stay inside the allocation) instead of a copy.
void leaveEmbreePadding(Mesh* m) {
  m->positions.reserve(m->positions.size() + 1);
}

// The height range auto's predictor multiplies: the field's own bounds, or (unknown) enough
// that the height sampled along each edge decides alone.
float heightRangeOf(const HeightField& height) {
  float lo = 0, hi = 0;
  if (height.range(&lo, &hi) && std::isfinite(hi - lo)) return hi - lo;
  return std::numeric_limits<float>::max();
}

// Dices every displaced instance (relief displacement, hybrid or auto, a material with a height);
// if the scene's triangle budget overflows, coarsens the rate and starts again (reported in
// the stats). Returns instance index → diced world mesh.
std::map<size_t, Mesh> diceDisplacedInstances(const Scene& scene, const FilmProjection& camera,
                                              DicingStats* statsOut) {
  const auto start = std::chrono::steady_clock::now();
  auto displaced = [&](const MeshInstance& inst) {
    const Mesh& mesh = scene.meshes[inst.mesh];
    return reliefDicesGeometry(scene.render.relief) && mesh.material >= 0 &&
           scene.materials[mesh.material].height != nullptr;
  };
  DicingOptions options;
  options.rate = scene.render.relief == ReliefMethod::Hybrid ? scene.render.hybridDicingRate
                                                             : scene.render.dicingRate;
  options.maxDepth = scene.render.dicingMaxDepth;
  const bool autoRelief = scene.render.relief == ReliefMethod::Auto;
  options.autoThreshold = scene.render.autoThreshold;
  options.coarseRate = options.rate * scene.render.autoCoarseFactor;
  options.maxTriangles = size_t(scene.render.dicingMaxTriangles);
  DicingStats stats;
  stats.rateRequested = options.rate;
  stats.maxDepth = options.maxDepth;
  stats.maxTriangles = options.maxTriangles;
  std::map<size_t, Mesh> dicedOf;  // instance index → diced world mesh
  std::vector<float> edgePixels;   // achieved, over every diced mesh
  size_t before = 0;
  double area = 0, fineArea = 0;  // of the diced base meshes, and auto's finely diced part
  for (size_t i = 0; i < scene.instances.size(); ++i)
    if (displaced(scene.instances[i]))
      before += scene.meshes[scene.instances[i].mesh].triangleCount();
  for (int attempt = 0; before > 0; ++attempt) {
    dicedOf.clear();
    edgePixels.clear();
    stats.edgesAtMaxDepth = 0;
    area = fineArea = 0;
    size_t budget = options.maxTriangles;
    bool fits = true;
    for (size_t i = 0; i < scene.instances.size() && fits; ++i) {
      const MeshInstance& inst = scene.instances[i];
      if (!displaced(inst)) continue;
      const Mesh& mesh = scene.meshes[inst.mesh];
      Mesh world = meshToWorld(mesh, inst.toWorld);
      Mesh out;
      DicedMeshReport report;
      const HeightField& height = *scene.materials[mesh.material].height;
      const ParallaxPredictor predictor(camera, heightRangeOf(height), scene.lights);
      DicingOptions meshOptions = options;
      if (autoRelief) meshOptions.autoPredictor = &predictor;
      fits = diceAndDisplace(world, height, camera, meshOptions, budget, &out, &report);
      if (fits) {
        budget -= out.triangleCount();
        dicedOf.emplace(i, std::move(out));
        if (edgePixels.empty())
          edgePixels = std::move(report.onScreenEdgePixels);
        else
          edgePixels.insert(edgePixels.end(), report.onScreenEdgePixels.begin(),
                            report.onScreenEdgePixels.end());
        stats.edgesAtMaxDepth += report.atMaxDepth;
        area += report.area;
        fineArea += report.fineArea;
      }
      // Failed attempts held their tables too: the peak is over all of them.
      stats.peakBytes = std::max(stats.peakBytes, report.peakBytes);
    }
    if (fits) break;
    warnOnce(scene.path + ": displacement at dicing rate " + std::to_string(options.rate) +
             " exceeds the triangle budget of " + std::to_string(options.maxTriangles) +
             " (render.dicing_max_triangles); coarsening");
    options.rate *= 2;
    options.coarseRate *= 2;
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.trianglesBefore = before;
  for (const auto& [i, m] : dicedOf) stats.trianglesAfter += m.triangleCount();
  stats.rateUsed = options.rate;
  stats.fineAreaFraction = area > 0 ? float(fineArea / area) : 0.0f;
  summariseEdgePixels(std::move(edgePixels), &stats);
  if (before > 0) {
    const std::string shortfall = dicingShortfall(stats, reliefMethodName(scene.render.relief));
    if (!shortfall.empty()) warnOnce(scene.path + ": " + shortfall);
  }
  *statsOut = stats;
  return dicedOf;
}

}  // namespace

SceneGeometry::SceneGeometry(const Scene& scene, const FilmProjection& camera,
                             DicingStats* dicing) {
  DicingStats stats;
  std::map<size_t, Mesh> dicedOf = diceDisplacedInstances(scene, camera, &stats);
  if (dicing) *dicing = stats;

  std::map<uint32_t, int> uses;
  for (size_t i = 0; i < scene.instances.size(); ++i)
    if (!dicedOf.count(i)) ++uses[scene.instances[i].mesh];
  std::map<uint32_t, int> prototypeOf;
  uint32_t objectId = 0;
  for (size_t index = 0; index < scene.instances.size(); ++index) {
    const MeshInstance& inst = scene.instances[index];
    const Mesh& mesh = scene.meshes[inst.mesh];
    GeometryRecord r;
    auto diced = dicedOf.find(index);
    if (diced != dicedOf.end()) {
      worldMeshes_.push_back(std::move(diced->second));
      // Displacement's shading is the base's: only hybrid's and auto's bump read the heights.
      if (scene.render.relief == ReliefMethod::Displacement)
        std::vector<float>().swap(worldMeshes_.back().heights);
      leaveEmbreePadding(&worldMeshes_.back());
      r.mesh = &worldMeshes_.back();
      r.material = mesh.material;
      r.objectId = objectId++;
      triangles_ += r.mesh->triangleCount();
      records_.push_back(r);
      continue;
    }
    r.material = mesh.material;
    r.objectId = objectId++;
    r.toWorld = inst.toWorld;
    r.normalToWorld = glm::transpose(glm::inverse(glm::mat3(inst.toWorld)));
    if (uses[inst.mesh] == 1) {
      worldMeshes_.push_back(meshToWorld(mesh, inst.toWorld));
      leaveEmbreePadding(&worldMeshes_.back());
      r.mesh = &worldMeshes_.back();
      r.instanced = false;
      r.toWorld = glm::mat4(1);
      r.normalToWorld = glm::mat3(1);
    } else {
      r.mesh = &mesh;
      r.instanced = true;
      if (!prototypeOf.count(inst.mesh)) {
        prototypeOf[inst.mesh] = int(prototypes_.size());
        prototypes_.push_back(&mesh);
      }
    }
    triangles_ += mesh.triangleCount();
    records_.push_back(r);
  }
}

size_t SceneGeometry::meshBytes() const {
  size_t bytes = 0;
  for (const auto& r : records_) {
    if (r.kind != GeometryRecord::Kind::Triangles) continue;
    const Mesh& m = *r.mesh;
    bytes += m.positions.size() * sizeof(glm::vec3) + m.normals.size() * sizeof(glm::vec3) +
             m.uvs.size() * sizeof(glm::vec2) + m.tangents.size() * sizeof(glm::vec4) +
             m.indices.size() * sizeof(uint32_t) + m.heights.size() * sizeof(float) +
             m.colors.size() * sizeof(glm::vec4) + m.uvs1.size() * sizeof(glm::vec2);
  }
  return bytes;
}

uint32_t SceneGeometry::addSphere(const glm::vec3& centre, float radius, const Color& radiance,
                                  int light) {
  GeometryRecord r;
  r.kind = GeometryRecord::Kind::Sphere;
  r.centre = centre;
  r.radius = radius;
  r.radiance = radiance;
  r.light = light;
  r.objectId = uint32_t(records_.size());
  records_.push_back(r);
  return uint32_t(records_.size() - 1);
}

void SceneGeometry::shadingPoint(const Hit& hit, const Ray& ray, ShadingPoint* sp) const {
  const GeometryRecord& r = records_[hit.record];
  sp->objectId = r.objectId;
  sp->wo = -ray.d;
  sp->p = ray.o + ray.d * hit.t;
  sp->tangent = glm::vec4(0);
  sp->dndu = sp->dndv = glm::vec3(0);
  if (r.kind == GeometryRecord::Kind::Sphere) {
    const glm::vec3 n = glm::normalize(sp->p - r.centre);
    sp->ng = sp->n = n;
    const float phi = std::atan2(n.x, n.z);
    sp->uv =
        glm::vec2(phi * (0.5f * kInvPi) + 0.5f, std::acos(glm::clamp(n.y, -1.f, 1.f)) * kInvPi);
    sp->hasUV = true;
    sp->uv1 = sp->uv;
    sp->color = glm::vec4(1);
    sp->dpdu = glm::vec3(n.z, 0, -n.x) * (2 * kPi * r.radius);
    sp->dpdv = glm::cross(sp->dpdu, n);
    sp->frontFace = glm::dot(sp->wo, n) > 0;
    sp->frame = Frame::fromNormalTangent(n, sp->dpdu);
    computeSurfaceDifferentials(ray, hit.t, sp);
    return;
  }
  const glm::mat4* toWorld = r.instanced ? &r.toWorld : nullptr;
  meshSurfaceAt(*r.mesh, toWorld, r.normalToWorld, hit.prim, hit.b1, hit.b2, sp);
  sp->frontFace = glm::dot(sp->wo, sp->ng) > 0;
  computeSurfaceDifferentials(ray, hit.t, sp);
  computeUv1Differentials(*r.mesh, toWorld, hit.prim, sp);
}

glm::vec3 SceneGeometry::smoothSurfacePoint(const Hit& hit, const glm::vec3& p) const {
  const GeometryRecord& r = records_[hit.record];
  if (r.kind != GeometryRecord::Kind::Triangles || r.mesh->normals.empty()) return p;
  const Mesh& m = *r.mesh;
  const float b[3] = {1 - hit.b1 - hit.b2, hit.b1, hit.b2};
  glm::vec3 lift(0);
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = m.indices[3 * hit.prim + k];
    glm::vec3 v = m.positions[i], n = m.normals[i];
    if (r.instanced) {
      v = glm::vec3(r.toWorld * glm::vec4(v, 1));
      n = r.normalToWorld * n;
    }
    const float len = glm::length(n);
    if (!(len > 0) || !std::isfinite(len)) return p;
    n /= len;
    // Below vertex k's tangent plane by -d: lift by that much along its normal.
    const float d = glm::dot(p - v, n);
    if (d < 0) lift -= b[k] * d * n;
  }
  const glm::vec3 out = p + lift;
  return std::isfinite(out.x + out.y + out.z) ? out : p;
}

}  // namespace relief

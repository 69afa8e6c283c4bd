// The renderer's view of the geometry: one record per Embree geometry, with the mesh data
// needed to turn a hit (record, triangle, barycentrics) into a ShadingPoint.
//
// Meshes used by one instance are flattened into world space (fastest to trace and shade);
// meshes used by several instances stay in object space and are traced as Embree
// instances, their records carrying the transform.
#pragma once
#include <relief/plugin.h>

#include <deque>
#include <vector>

#include "core/film_projection.h"
#include "core/ray.h"
#include "displacement/dicing.h"
#include "scene/scene.h"
#include "scene/surface.h"  // computeSurfaceDifferentials, meshSurfaceAt

namespace relief {

struct GeometryRecord {
  enum class Kind { Triangles, Sphere } kind = Kind::Triangles;
  const Mesh* mesh = nullptr;  // world space unless `instanced`
  bool instanced = false;
  glm::mat4 toWorld{1};
  glm::mat3 normalToWorld{1};
  int material = -1;    // Scene::materials index
  int light = -1;       // index into the light list when this geometry emits
  glm::vec3 centre{0};  // sphere lights
  float radius = 0;
  Color radiance{0};  // sphere lights' emitted radiance
  uint32_t objectId = 0;
};

// What the accelerator reports.
struct Hit {
  float t = 0;
  uint32_t record = 0, prim = 0;
  float b1 = 0, b2 = 0;  // barycentrics of vertices 1 and 2
};

class SceneGeometry {
 public:
  // With relief == Displacement, meshes whose material has a height are diced for `camera`
  // and displaced (stats in `dicing`).
  SceneGeometry(const Scene& scene, const FilmProjection& camera, DicingStats* dicing = nullptr);

  const std::vector<GeometryRecord>& records() const { return records_; }
  std::vector<GeometryRecord>& records() { return records_; }
  // Object-space meshes that several instances share (one Embree prototype each).
  const std::vector<const Mesh*>& prototypes() const { return prototypes_; }
  size_t triangleCount() const { return triangles_; }
  size_t meshBytes() const;  // vertex and index memory of the traced meshes

  // Adds a sphere (a sphere light's visible surface); returns its record index.
  uint32_t addSphere(const glm::vec3& centre, float radius, const Color& radiance, int light);

  // Fills everything a material needs at the hit, including ray differentials on the surface.
  void shadingPoint(const Hit& hit, const Ray& ray, ShadingPoint* sp) const;

  // Hanika's shadow-terminator fix ("Hacking the Shadow Terminator", Ray Tracing Gems II,
  // ch. 4, 2021): the hit point lifted onto the smooth surface the vertex normals describe —
  // each vertex's tangent plane is a local guess of that surface, and p is pushed out of the
  // planes it lies below, weighted by the barycentrics. Shadow rays leaving from there no
  // longer hit the flat neighbouring facets, which is what turns a coarse mesh's terminator
  // into a staircase. p itself for spheres, meshes without normals, and flat facets.
  glm::vec3 smoothSurfacePoint(const Hit& hit, const glm::vec3& p) const;

 private:
  std::deque<Mesh> worldMeshes_;  // stable addresses
  std::vector<GeometryRecord> records_;
  std::vector<const Mesh*> prototypes_;
  size_t triangles_ = 0;
};

}  // namespace relief

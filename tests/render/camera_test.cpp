// Camera rays and their differentials. The offset rays of a camera ray must be exactly the
// rays of the neighbouring pixels (that is what texture filtering assumes), and the
// differentials mapped onto a surface (dp/dx, du/dx, ...) must match the finite differences
// of where neighbouring pixels' rays actually hit: exactly on a plane, to first order on a
// curved surface.
#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "accel/embree_accel.h"
#include "geometry/scene_geometry.h"
#include "render/renderer.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

void expectNearVec(const glm::vec3& got, const glm::vec3& want, float tolerance,
                   const std::string& what) {
  EXPECT_LE(glm::length(got - want), tolerance)
      << what << ": got (" << got.x << ", " << got.y << ", " << got.z << "), want (" << want.x
      << ", " << want.y << ", " << want.z << ")";
}

TEST(Camera, OffsetRaysAreTheNeighbouringPixelsRays) {
  const Camera camera =
      Camera::lookAt(glm::vec3(1, 2, 3), glm::vec3(-0.5f, 0.2f, 0), glm::vec3(0, 1, 0), 50, 64, 48);
  const float positions[][2] = {{0, 0},         {0.5f, 0.5f},   {31.25f, 23.75f},
                                {63.5f, 47.5f}, {10.1f, 40.9f}, {-3, 60}};
  for (const auto& xy : positions) {
    const Ray r = camera.generate(xy[0], xy[1]);
    const Ray right = camera.generate(xy[0] + 1, xy[1]);
    const Ray down = camera.generate(xy[0], xy[1] + 1);
    SCOPED_TRACE("film (" + std::to_string(xy[0]) + ", " + std::to_string(xy[1]) + ")");
    ASSERT_TRUE(r.hasDifferentials);
    EXPECT_NEAR(glm::length(r.d), 1.0f, 1e-6f);
    expectNearVec(r.rxD, right.d, 1e-5f, "rxD");
    expectNearVec(r.ryD, down.d, 1e-5f, "ryD");
    expectNearVec(r.rxO, r.o, 0, "rxO");
    expectNearVec(r.ryO, r.o, 0, "ryO");
    // project() inverts generate(): any point along the ray lands back on the film position.
    glm::vec2 film;
    ASSERT_TRUE(camera.project(r.o + r.d * 7.0f, &film));
    EXPECT_NEAR(film.x, xy[0], 1e-3f);
    EXPECT_NEAR(film.y, xy[1], 1e-3f);
  }
}

TEST(Camera, ImageAxesAndFieldOfView) {
  const int w = 40, h = 20;
  const float fov = 60;
  const Camera camera =
      Camera::lookAt(glm::vec3(0), glm::vec3(0, 0, -1), glm::vec3(0, 1, 0), fov, w, h);
  // The centre of the film looks at the target; +x is right (+X), +y is down (−Y).
  expectNearVec(camera.generate(w / 2.0f, h / 2.0f).d, glm::vec3(0, 0, -1), 1e-6f, "centre");
  EXPECT_GT(camera.generate(w, h / 2.0f).d.x, 0);
  EXPECT_LT(camera.generate(w / 2.0f, h).d.y, 0);
  // The top and bottom edges of the film are fov apart; the aspect ratio widens x.
  const glm::vec3 top = camera.generate(w / 2.0f, 0).d,
                  bottom = camera.generate(w / 2.0f, float(h)).d;
  EXPECT_NEAR(glm::degrees(std::acos(glm::dot(top, bottom))), fov, 1e-3);
  const glm::vec3 left = camera.generate(0, h / 2.0f).d;
  EXPECT_NEAR(-left.x / -left.z, std::tan(glm::radians(fov / 2)) * w / h, 1e-5);
}

// Geometry and an accelerator for one scene, to trace single rays.
struct Tracer {
  Scene scene;
  std::unique_ptr<SceneGeometry> geometry;
  std::unique_ptr<EmbreeAccel> accel;
  Camera camera;

  Tracer(const json& sceneJson, const TempDir& dir) {
    scene = loadScene(writeSceneFile(dir / "scene.json", sceneJson));
    camera = makeCamera(scene);
    geometry = std::make_unique<SceneGeometry>(scene, camera);
    accel = std::make_unique<EmbreeAccel>(*geometry);
  }
  // The shading point seen through film position (fx, fy); false when the ray escapes.
  bool shade(float fx, float fy, ShadingPoint* sp) const {
    const Ray ray = camera.generate(fx, fy);
    Hit hit;
    if (!accel->intersect(ray, &hit)) return false;
    geometry->shadingPoint(hit, ray, sp);
    return true;
  }
};

json oneObjectScene(const json& object, const glm::vec3& eye, const glm::vec3& target, int w,
                    int h) {
  return {
      {"render", {{"width", w}, {"height", h}, {"spp", 1}}},
      {"camera",
       {{"position", {eye.x, eye.y, eye.z}},
        {"look_at", {target.x, target.y, target.z}},
        {"fov", 45}}},
      {"objects", json::array({object})},
  };
}

// A 6×4 plane with UV scale (2, 3): u = 2 (x/6 + ½), v = 3 (z/4 + ½), seen at a slant so
// that the footprint changes across the image and dp/dx, dp/dy are far from orthogonal.
TEST(SurfaceDifferentials, PlaneMatchesNeighbouringHits) {
  TempDir dir("relief-camera");
  const json plane = {
      {"type", "plane"}, {"size", {6, 4}}, {"uv_scale", {2, 3}}, {"rotation", {0, 20, 0}}};
  const Tracer tracer(oneObjectScene(plane, {1.5f, 1.2f, 3.0f}, {-0.3f, 0, 0.2f}, 48, 36), dir);
  int checked = 0;
  for (int y = 4; y < 36; y += 6)
    for (int x = 2; x < 46; x += 7) {
      const float fx = x + 0.5f, fy = y + 0.5f;
      ShadingPoint sp, spRight, spDown;
      if (!tracer.shade(fx, fy, &sp) || !tracer.shade(fx + 1, fy, &spRight) ||
          !tracer.shade(fx, fy + 1, &spDown))
        continue;
      SCOPED_TRACE("pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      ASSERT_TRUE(sp.hasDifferentials);
      const glm::vec3 fdx = spRight.p - sp.p, fdy = spDown.p - sp.p;
      // A plane is its own tangent plane: the match is exact up to float rounding.
      expectNearVec(sp.dpdx, fdx, 1e-3f * glm::length(fdx), "dpdx");
      expectNearVec(sp.dpdy, fdy, 1e-3f * glm::length(fdy), "dpdy");
      // UV differences are ~0.01: float rounding of the UVs themselves is ~1e-7.
      const glm::vec2 duvx = spRight.uv - sp.uv, duvy = spDown.uv - sp.uv;
      EXPECT_LE(glm::length(sp.duvdx() - duvx), 1e-3f * glm::length(duvx) + 1e-6f)
          << "du/dx " << sp.dudx << " vs " << duvx.x << ", dv/dx " << sp.dvdx << " vs " << duvx.y;
      EXPECT_LE(glm::length(sp.duvdy() - duvy), 1e-3f * glm::length(duvy) + 1e-6f)
          << "du/dy " << sp.dudy << " vs " << duvy.x << ", dv/dy " << sp.dvdy << " vs " << duvy.y;
      // And the chain rule closes: dp/dx = dp/du du/dx + dp/dv dv/dx.
      expectNearVec(sp.dpdu * sp.dudx + sp.dpdv * sp.dvdx, sp.dpdx, 1e-3f * glm::length(fdx),
                    "chain rule x");
      ++checked;
    }
  EXPECT_GT(checked, 20);
}

// computeSurfaceDifferentials on its own, on a hand-made plane point: the offset rays meet
// the tangent plane where plain ray–plane intersection says they do.
TEST(SurfaceDifferentials, DirectCallOnAHandMadePlane) {
  const Camera camera =
      Camera::lookAt(glm::vec3(0.5f, 3, 2), glm::vec3(0), glm::vec3(0, 1, 0), 40, 32, 32);
  auto hitY0 = [](const glm::vec3& o, const glm::vec3& d) { return o + d * (-o.y / d.y); };
  for (float fx : {3.5f, 16.0f, 28.25f})
    for (float fy : {2.5f, 16.0f, 30.5f}) {
      const Ray ray = camera.generate(fx, fy);
      const float t = -ray.o.y / ray.d.y;
      ShadingPoint sp;
      sp.p = ray.o + ray.d * t;
      sp.ng = sp.n = glm::vec3(0, 1, 0);
      sp.dpdu = glm::vec3(4, 0, 0);   // u = x / 4
      sp.dpdv = glm::vec3(0, 0, -2);  // v = −z / 2
      computeSurfaceDifferentials(ray, t, &sp);
      ASSERT_TRUE(sp.hasDifferentials);
      const glm::vec3 px = hitY0(ray.o, camera.generate(fx + 1, fy).d);
      const glm::vec3 py = hitY0(ray.o, camera.generate(fx, fy + 1).d);
      const glm::vec3 fdx = px - sp.p, fdy = py - sp.p;
      expectNearVec(sp.dpdx, fdx, 1e-4f * glm::length(fdx) + 1e-6f, "dpdx");
      expectNearVec(sp.dpdy, fdy, 1e-4f * glm::length(fdy) + 1e-6f, "dpdy");
      EXPECT_NEAR(sp.dudx, fdx.x / 4, 1e-4f * glm::length(fdx));
      EXPECT_NEAR(sp.dvdx, -fdx.z / 2, 1e-4f * glm::length(fdx));
      EXPECT_NEAR(sp.dudy, fdy.x / 4, 1e-4f * glm::length(fdy));
      EXPECT_NEAR(sp.dvdy, -fdy.z / 2, 1e-4f * glm::length(fdy));
    }
}

// On a (finely tessellated) sphere the tangent plane is only a first-order model: central
// differences of the neighbours' hits agree within a few % where the surface faces the
// camera.
TEST(SurfaceDifferentials, SphereMatchesCentralDifferences) {
  TempDir dir("relief-camera");
  const json sphere = {{"type", "sphere"}, {"radius", 1}, {"segments", 512}, {"rings", 256}};
  const Tracer tracer(oneObjectScene(sphere, {0.3f, 0.4f, 3.5f}, {0, 0, 0}, 96, 96), dir);
  int checked = 0;
  for (int y = 20; y < 80; y += 9)
    for (int x = 20; x < 80; x += 9) {
      const float fx = x + 0.5f, fy = y + 0.5f;
      ShadingPoint sp, r, l, d, u;
      if (!tracer.shade(fx, fy, &sp) || !tracer.shade(fx + 1, fy, &r) ||
          !tracer.shade(fx - 1, fy, &l) || !tracer.shade(fx, fy + 1, &d) ||
          !tracer.shade(fx, fy - 1, &u))
        continue;
      if (glm::dot(sp.n, sp.wo) < 0.6f) continue;      // near the silhouette the model breaks down
      if (std::abs(r.uv.x - l.uv.x) > 0.5f) continue;  // straddles the u seam
      SCOPED_TRACE("pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      ASSERT_TRUE(sp.hasDifferentials);
      const glm::vec3 fdx = 0.5f * (r.p - l.p), fdy = 0.5f * (d.p - u.p);
      expectNearVec(sp.dpdx, fdx, 0.03f * glm::length(fdx), "dpdx");
      expectNearVec(sp.dpdy, fdy, 0.03f * glm::length(fdy), "dpdy");
      const glm::vec2 duvx = 0.5f * (r.uv - l.uv), duvy = 0.5f * (d.uv - u.uv);
      EXPECT_LE(glm::length(sp.duvdx() - duvx), 0.05f * glm::length(duvx));
      EXPECT_LE(glm::length(sp.duvdy() - duvy), 0.05f * glm::length(duvy));
      ++checked;
    }
  EXPECT_GT(checked, 15);
}

}  // namespace
}  // namespace relief::test

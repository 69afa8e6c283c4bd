// Procedural plane and sphere: counts, analytic normals, UV layout, winding, tangent
// direction against the triangles' own ∂P/∂u, and parameter validation.
#include "scene/procedural.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using test::inputErrorOf;

// ∂P/∂u of one triangle from its positions and UVs (the slides' 2×2 solve).
glm::dvec3 triangleDpdu(const Mesh& mesh, size_t t) {
  const uint32_t* tri = &mesh.indices[3 * t];
  const glm::dvec3 p = glm::dvec3(mesh.positions[tri[1]]) - glm::dvec3(mesh.positions[tri[0]]);
  const glm::dvec3 q = glm::dvec3(mesh.positions[tri[2]]) - glm::dvec3(mesh.positions[tri[0]]);
  const glm::dvec2 a = glm::dvec2(mesh.uvs[tri[1]]) - glm::dvec2(mesh.uvs[tri[0]]);
  const glm::dvec2 b = glm::dvec2(mesh.uvs[tri[2]]) - glm::dvec2(mesh.uvs[tri[0]]);
  return (b.y * p - a.y * q) / (a.x * b.y - b.x * a.y);
}

glm::dvec3 triangleNormal(const Mesh& mesh, size_t t) {
  const uint32_t* tri = &mesh.indices[3 * t];
  const glm::dvec3 p0(mesh.positions[tri[0]]);
  return glm::cross(glm::dvec3(mesh.positions[tri[1]]) - p0,
                    glm::dvec3(mesh.positions[tri[2]]) - p0);
}

TEST(Plane, CountsNormalsUvsAndDerivatives) {
  const nlohmann::json spec = {{"size", {3.0, 2.0}}, {"subdivisions", 3}, {"uv_scale", {2.0, 4.0}}};
  const Mesh mesh = makePlane(spec, "test: plane");
  EXPECT_EQ(mesh.name, "test: plane");
  EXPECT_EQ(mesh.vertexCount(), 16u);
  EXPECT_EQ(mesh.triangleCount(), 18u);
  ASSERT_EQ(mesh.normals.size(), mesh.vertexCount());
  ASSERT_EQ(mesh.uvs.size(), mesh.vertexCount());
  ASSERT_EQ(mesh.tangents.size(), mesh.vertexCount());
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    const glm::vec3 p = mesh.positions[v];
    EXPECT_EQ(mesh.normals[v], glm::vec3(0, 1, 0));
    EXPECT_EQ(p.y, 0.0f);
    EXPECT_LE(std::fabs(p.x), 1.5f + 1e-6f);
    EXPECT_LE(std::fabs(p.z), 1.0f + 1e-6f);
    // u along +X, v along +Z, scaled by uv_scale.
    EXPECT_NEAR(mesh.uvs[v].x, (p.x / 3.0f + 0.5f) * 2.0f, 1e-5f);
    EXPECT_NEAR(mesh.uvs[v].y, (p.z / 2.0f + 0.5f) * 4.0f, 1e-5f);
    EXPECT_EQ(mesh.tangents[v], glm::vec4(1, 0, 0, 1));
  }
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const glm::dvec3 dpdu = triangleDpdu(mesh, t);
    EXPECT_NEAR(dpdu.x, 3.0 / 2.0, 1e-5);
    EXPECT_NEAR(dpdu.y, 0.0, 1e-6);
    EXPECT_NEAR(dpdu.z, 0.0, 1e-5);
    EXPECT_GT(triangleNormal(mesh, t).y, 0.0) << "triangle " << t << " is wound clockwise";
  }
  // glTF bitangent cross(N, T)·w must point toward decreasing v (-Z here).
  const glm::vec3 bitangent =
      glm::cross(mesh.normals[0], glm::vec3(mesh.tangents[0])) * mesh.tangents[0].w;
  EXPECT_EQ(bitangent, glm::vec3(0, 0, -1));
  EXPECT_NO_THROW(validateMesh(mesh));
}

TEST(Plane, Defaults) {
  const Mesh mesh = makePlane(nlohmann::json::object(), "defaults");
  EXPECT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(mesh.triangleCount(), 2u);
  float lo = 1e9f, hi = -1e9f;
  for (const glm::vec2& uv : mesh.uvs)
    lo = std::min({lo, uv.x, uv.y}), hi = std::max({hi, uv.x, uv.y});
  EXPECT_EQ(lo, 0.0f);
  EXPECT_EQ(hi, 1.0f);
  for (const glm::vec3& p : mesh.positions) EXPECT_EQ(std::fabs(p.x) + std::fabs(p.z), 2.0f);
}

TEST(Plane, RejectsBadParameters) {
  for (const nlohmann::json& spec :
       {nlohmann::json{{"size", {-1.0, 2.0}}}, nlohmann::json{{"size", 0}},
        nlohmann::json{{"subdivisions", 0}}, nlohmann::json{{"subdivisions", 4097}},
        nlohmann::json{{"subdivisions", 2.5}}, nlohmann::json{{"uv_scale", "big"}},
        nlohmann::json{{"size", {1.0, 2.0, 3.0}}}}) {
    const std::string message = inputErrorOf([&] { makePlane(spec, "scene.json: shapes[2]"); });
    EXPECT_NE(message.find("scene.json: shapes[2]"), std::string::npos) << spec << ": " << message;
  }
}

TEST(Sphere, CountsNormalsAndUvs) {
  const float radius = 2.5f;
  const Mesh mesh = makeSphere({{"radius", radius}, {"segments", 16}, {"rings", 8}}, "ball");
  EXPECT_EQ(mesh.vertexCount(), size_t(2 * 16 + 7 * 17));
  EXPECT_EQ(mesh.triangleCount(), size_t(2 * 16 * 7));
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    const glm::vec3 n = mesh.normals[v], p = mesh.positions[v];
    const glm::vec2 uv = mesh.uvs[v];
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
    EXPECT_NEAR(glm::length(n - p / radius), 0.0f, 1e-6f) << "vertex " << v;
    ASSERT_GE(uv.x, 0.0f);
    ASSERT_LE(uv.x, 1.0f);
    ASSERT_GE(uv.y, 0.0f);
    ASSERT_LE(uv.y, 1.0f);
    // v = θ/π from the north pole; u = φ/2π with P = r(sin θ cos φ, cos θ, -sin θ sin φ).
    EXPECT_NEAR(uv.y, std::acos(std::clamp(n.y, -1.0f, 1.0f)) / M_PI, 1e-5);
    if (uv.y > 0 && uv.y < 1) {
      double u = std::atan2(-n.z, n.x) / (2 * M_PI);
      if (u < 0) u += 1;
      if (uv.x == 1.0f && u < 0.5) u += 1;  // the duplicated seam column
      EXPECT_NEAR(uv.x, u, 1e-5) << "vertex " << v;
    }
    // Tangent: unit, ⟂ N, w = +1.
    const glm::vec4 t = mesh.tangents[v];
    EXPECT_NEAR(glm::length(glm::vec3(t)), 1.0f, 1e-6f);
    EXPECT_NEAR(glm::dot(glm::vec3(t), n), 0.0f, 1e-6f);
    EXPECT_EQ(t.w, 1.0f);
  }
  EXPECT_NO_THROW(validateMesh(mesh));
}

TEST(Sphere, WindingTangentsAndClosedSurface) {
  const Mesh mesh = makeSphere({{"segments", 24}, {"rings", 12}}, "ball");
  const double segmentAngle = 2 * M_PI / 24;
  std::map<std::pair<std::tuple<float, float, float>, std::tuple<float, float, float>>, int> edges;
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const uint32_t* tri = &mesh.indices[3 * t];
    const glm::dvec3 centroid =
        (glm::dvec3(mesh.positions[tri[0]]) + glm::dvec3(mesh.positions[tri[1]]) +
         glm::dvec3(mesh.positions[tri[2]])) /
        3.0;
    EXPECT_GT(glm::dot(triangleNormal(mesh, t), centroid), 0.0)
        << "triangle " << t << " faces inward";
    // Each vertex tangent is within a segment's angle of the triangle's own ∂P/∂u.
    const glm::dvec3 dpdu = glm::normalize(triangleDpdu(mesh, t));
    for (int k = 0; k < 3; ++k) {
      const double c = glm::dot(dpdu, glm::dvec3(glm::vec3(mesh.tangents[tri[k]])));
      EXPECT_GT(c, std::cos(segmentAngle)) << "triangle " << t << " corner " << k;
    }
    for (int k = 0; k < 3; ++k) {
      auto a = mesh.positions[tri[k]], b = mesh.positions[tri[(k + 1) % 3]];
      auto ka = std::make_tuple(a.x, a.y, a.z), kb = std::make_tuple(b.x, b.y, b.z);
      if (ka == kb) continue;
      edges[std::minmax(ka, kb)]++;
    }
  }
  // Welded by position the sphere is closed: every edge borders exactly two triangles.
  for (const auto& [edge, count] : edges) ASSERT_EQ(count, 2);
}

TEST(Sphere, AreaConvergesToFourPiRSquared) {
  double previousError = 1e9;
  for (int n : {8, 16, 32}) {
    const Mesh mesh = makeSphere({{"segments", 2 * n}, {"rings", n}}, "ball");
    double area = 0;
    for (size_t t = 0; t < mesh.triangleCount(); ++t)
      area += 0.5 * glm::length(triangleNormal(mesh, t));
    const double error = std::fabs(area - 4 * M_PI);
    EXPECT_LT(error, previousError / 3.5) << n;  // second order: ~4× per halving
    previousError = error;
  }
}

TEST(Sphere, RejectsBadParameters) {
  for (const nlohmann::json& spec :
       {nlohmann::json{{"radius", 0}}, nlohmann::json{{"radius", -2}},
        nlohmann::json{{"segments", 2}}, nlohmann::json{{"segments", 5000}},
        nlohmann::json{{"rings", 1}}, nlohmann::json{{"rings", "many"}}}) {
    const std::string message = inputErrorOf([&] { makeSphere(spec, "scene.json: shapes[0]"); });
    EXPECT_NE(message.find("scene.json: shapes[0]"), std::string::npos) << spec << ": " << message;
  }
}

}  // namespace
}  // namespace relief

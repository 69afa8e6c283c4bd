// A loaded scene: meshes and instances in object space, resolved materials, light
// descriptions, camera and render settings. Everything the renderer needs, nothing of Embree.
#pragma once
#include <relief/plugin.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene/mesh.h"
#include "scene/resources.h"

namespace relief {

// How surface relief is rendered. One scene renders with any of them.
// How a material's relief is drawn. The first four are the original comparison; parallax,
// pom and hybrid complete the seed's line-up (parallax and steep parallax mapping;
// displacement + bump).
enum class ReliefMethod { None, Bump, Normal, Displacement, Parallax, Pom, Hybrid, Auto };
ReliefMethod parseReliefMethod(const std::string& name);  // throws InputError
const char* reliefMethodName(ReliefMethod m);
// Every method, in the order comparisons show them.
const std::vector<ReliefMethod>& allReliefMethods();
// Displacement, hybrid and auto dice and displace the geometry.
inline bool reliefDicesGeometry(ReliefMethod m) {
  return m == ReliefMethod::Displacement || m == ReliefMethod::Hybrid || m == ReliefMethod::Auto;
}
// Hybrid and auto bump what their mesh misses (their diced meshes keep the vertex heights).
inline bool reliefBumpsTheRest(ReliefMethod m) {
  return m == ReliefMethod::Hybrid || m == ReliefMethod::Auto;
}

// Where shadow rays leave a mesh with smooth normals (the shadow-terminator problem).
enum class ShadowTerminatorFix { None, Hanika };

struct RenderSettings {
  int width = 640, height = 480;
  int spp = 16;
  std::string integrator = "path";  // "path" | "whitted"
  int maxDepth = 8;
  std::string filter = "gaussian";  // "gaussian" | "box"
  float filterRadius = 1.5f;        // pixels (gaussian)
  uint32_t seed = 0;
  ReliefMethod relief = ReliefMethod::None;
  float dicingRate = 1.0f;        // pixels per edge, for displacement
  float hybridDicingRate = 4.0f;  // pixels per edge, for hybrid's coarse mesh
  // Auto (displacement/parallax_predictor.h): geometry at dicingRate where the predicted
  // parallax exceeds autoThreshold pixels, a mesh autoCoarseFactor times coarser elsewhere.
  float autoThreshold = 0.5f;
  float autoCoarseFactor = 4.0f;
  // The dicer's caps: halvings per base edge, and triangles over the scene (over it, the rate
  // coarsens until the dicing fits).
  int dicingMaxDepth = 12;
  int dicingMaxTriangles = 16 << 20;
  ShadowTerminatorFix shadowTerminator = ShadowTerminatorFix::Hanika;
};

struct CameraSettings {
  glm::vec3 position{0, 1, 5}, lookAt{0, 0, 0}, up{0, 1, 0};
  float fovY = 40;                   // degrees
  std::optional<glm::mat4> toWorld;  // from glTF cameras
};

enum class LightType { Point, Directional, Sphere, Environment };
struct LightDesc {
  LightType type = LightType::Point;
  glm::vec3 position{0}, direction{0, -1, 0};
  Color color{1};       // intensity (point, W/sr), irradiance (directional), radiance (sphere, env)
  float radius = 0.1f;  // sphere
  std::string file;     // environment map (lat-long EXR), empty = constant
  float rotationDeg = 0;
};

// A material as declared, and its relief (if any): the height drives every method.
struct MaterialSlot {
  std::string name;
  const Material* base = nullptr;       // the material without relief
  const Material* shaded = nullptr;     // what the renderer uses for the chosen method
  const HeightField* height = nullptr;  // scaled, null when the material has no relief
  nlohmann::json reliefSpec;            // the "relief" object as written
  // A glTF material's normal map with no height: its only relief (base = without the map).
  bool authoredNormalMap = false;
};

struct Scene {
  std::string path;  // the scene file (for messages)
  std::unique_ptr<SceneResources> resources;
  std::vector<Mesh> meshes;
  std::vector<MeshInstance> instances;
  std::vector<MaterialSlot> materials;  // Mesh::material indexes this
  std::vector<LightDesc> lights;        // analytic lights; emissive meshes come from materials
  CameraSettings camera;
  RenderSettings render;

  bool hasRelief() const;              // a material has a height
  bool hasAuthoredNormalMaps() const;  // a glTF material has a normal map and no height
  size_t triangleCount() const;        // over instances
};

// Overrides from the command line, applied while loading.
struct SceneOverrides {
  std::optional<int> width, height, spp, maxDepth;
  std::optional<uint32_t> seed;
  std::optional<std::string> integrator;
  std::optional<ReliefMethod> relief;
  std::optional<float> dicingRate;
  std::optional<float> autoThreshold;
  // Folders searched, after the scene's own, for relative file names (Mitsuba's -a).
  std::vector<std::string> searchPaths;
};

// Loads a relief JSON scene, or a plain .gltf/.glb (default camera and light when it has none).
// Throws InputError naming the file (and line, for JSON syntax errors).
Scene loadScene(const std::string& path, const SceneOverrides& overrides = {});

// The same from JSON already in memory (a study's variant of a scene): `path` names it in
// messages, `baseDir` resolves its relative file names.
Scene loadSceneJson(const nlohmann::json& root, const std::string& path, const std::string& baseDir,
                    const SceneOverrides& overrides = {});
// Parses a JSON scene file (line and column in syntax errors).
nlohmann::json readSceneJson(const std::string& path);

// The default scene, scenes/default.json compiled into relief: loadScene and readSceneJson
// take defaultScenePath() (kDefaultSceneName, which names it in messages and stats) for it.
inline constexpr const char* kDefaultSceneName = "(default scene: scenes/default.json)";
std::string defaultScenePath();
std::string defaultSceneJson();  // its text, compiled in (cmake/EmbedFiles.cmake)

}  // namespace relief

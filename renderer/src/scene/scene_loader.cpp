// Reads relief's JSON scene format (documented in scenes/README.md) and plain glTF files.
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "core/json_checks.h"
#include "scene/gltf_loader.h"
#include "scene/procedural.h"
#include "scene/relief_methods.h"
#include "scene/scene.h"
#include "scene/tangents.h"
#include "scene_files.h"  // generated: scenes/default.json

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

ReliefMethod parseReliefMethod(const std::string& name) {
  if (name == "none") return ReliefMethod::None;
  if (name == "bump") return ReliefMethod::Bump;
  if (name == "normal") return ReliefMethod::Normal;
  if (name == "displacement") return ReliefMethod::Displacement;
  if (name == "parallax") return ReliefMethod::Parallax;
  if (name == "pom") return ReliefMethod::Pom;
  if (name == "hybrid") return ReliefMethod::Hybrid;
  if (name == "auto") return ReliefMethod::Auto;
  throw InputError("unknown relief method '" + name +
                   "' (expected none, bump, normal, displacement, parallax, pom, hybrid or auto)");
}

const std::vector<ReliefMethod>& allReliefMethods() {
  static const std::vector<ReliefMethod> all = {
      ReliefMethod::None, ReliefMethod::Bump,   ReliefMethod::Normal, ReliefMethod::Parallax,
      ReliefMethod::Pom,  ReliefMethod::Hybrid, ReliefMethod::Auto,   ReliefMethod::Displacement};
  return all;
}

const char* reliefMethodName(ReliefMethod m) {
  switch (m) {
    case ReliefMethod::None:
      return "none";
    case ReliefMethod::Bump:
      return "bump";
    case ReliefMethod::Normal:
      return "normal";
    case ReliefMethod::Displacement:
      return "displacement";
    case ReliefMethod::Parallax:
      return "parallax";
    case ReliefMethod::Pom:
      return "pom";
    case ReliefMethod::Hybrid:
      return "hybrid";
    case ReliefMethod::Auto:
      return "auto";
  }
  return "?";
}

bool Scene::hasRelief() const {
  for (const auto& m : materials)
    if (m.height) return true;
  return false;
}

bool Scene::hasAuthoredNormalMaps() const {
  for (const auto& m : materials)
    if (m.authoredNormalMap) return true;
  return false;
}

size_t Scene::triangleCount() const {
  size_t n = 0;
  for (const auto& inst : instances) n += meshes[inst.mesh].triangleCount();
  return n;
}

std::string defaultScenePath() {
  return kDefaultSceneName;
}

std::string defaultSceneJson() {
  return std::string(embedded::scene_files("default.json"));
}

namespace {

constexpr int64_t kMaxSide = 16384, kMaxSpp = 1 << 20, kMaxDepth = 1024;
constexpr float kMinFilterRadius = 0.5f, kMaxFilterRadius = 16.0f;  // pixels

std::string formatFloat(float v) {
  return formatString("%g", double(v));
}

// The keys each object of the format may hold (scenes/README.md); anything else is warned
// about with the nearest of these as a suggestion.
const std::vector<std::string> kTopLevelKeys = {"camera",  "render",  "materials", "lights",
                                                "objects", "$schema", "compare"};
const std::vector<std::string> kRenderKeys = {"width",
                                              "height",
                                              "spp",
                                              "max_depth",
                                              "integrator",
                                              "filter",
                                              "filter_radius",
                                              "seed",
                                              "dicing_rate",
                                              "hybrid_dicing_rate",
                                              "auto_threshold",
                                              "auto_coarse_factor",
                                              "dicing_max_depth",
                                              "dicing_max_triangles",
                                              "shadow_terminator",
                                              "relief"};
const std::vector<std::string> kCameraKeys = {"position", "look_at", "up", "fov"};
const std::map<std::string, std::vector<std::string>> kLightKeys = {
    {"point", {"type", "position", "intensity"}},
    {"directional", {"type", "direction", "irradiance"}},
    {"sphere", {"type", "center", "radius", "radiance"}},
    {"quad", {"type", "corner", "edge1", "edge2", "radiance", "two_sided"}},
    {"environment", {"type", "radiance", "scale", "rotation", "file"}}};
const std::vector<std::string> kTransformKeys = {"type",     "material", "matrix",
                                                 "position", "rotation", "scale"};
const std::map<std::string, std::vector<std::string>> kShapeKeys = {
    {"plane", {"size", "subdivisions", "uv_scale"}},
    {"sphere", {"radius", "segments", "rings"}},
    {"gltf", {"file", "materials", "relief", "up", "camera"}}};

// ---- small JSON readers that name the place in the file --------------------------------
struct Reader {
  std::string file;

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw InputError(file + ": " + where + ": " + msg);
  }
  float number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number, got " + quoteJson(j));
    const float v = j.get<float>();
    if (!std::isfinite(v)) fail(where, "number is not finite");
    return v;
  }
  glm::vec3 vec3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "expected [x, y, z], got " + quoteJson(j));
    return {number(j[0], where), number(j[1], where), number(j[2], where)};
  }
  Color color(const json& j, const std::string& where) const {
    if (j.is_number()) return Color(number(j, where));
    return vec3(j, where);
  }
  float numberOr(const json& obj, const char* key, float def, const std::string& where) const {
    return obj.contains(key) ? number(obj[key], where + "." + key) : def;
  }
  // Checked in 64 bits against [lo, hi] before narrowing, so 4294967298 is not 2.
  int64_t intOr(const json& obj, const char* key, int64_t def, int64_t lo, int64_t hi,
                const std::string& where) const {
    if (!obj.contains(key)) return def;
    try {
      return checkedInteger(obj[key], lo, hi, where + "." + key);
    } catch (const InputError& e) {
      throw InputError(file + ": " + e.what());
    }
  }
  std::string stringOr(const json& obj, const char* key, const std::string& def,
                       const std::string& where) const {
    if (!obj.contains(key)) return def;
    if (!obj[key].is_string())
      fail(where + "." + key, "expected a string, got " + quoteJson(obj[key]));
    return obj[key].get<std::string>();
  }
  // "position", "rotation" (degrees about X, then Y, then Z), "scale" (number or [x,y,z]),
  // or "matrix" (16 numbers, column-major as in glTF).
  glm::mat4 transform(const json& obj, const std::string& where) const {
    if (obj.contains("matrix")) {
      const json& m = obj["matrix"];
      if (!m.is_array() || m.size() != 16) fail(where + ".matrix", "expected 16 numbers");
      float v[16];
      for (int i = 0; i < 16; ++i) v[i] = number(m[i], where + ".matrix");
      return glm::make_mat4(v);
    }
    glm::mat4 t(1);
    if (obj.contains("position")) t = glm::translate(t, vec3(obj["position"], where + ".position"));
    if (obj.contains("rotation")) {
      const glm::vec3 r = glm::radians(vec3(obj["rotation"], where + ".rotation"));
      t = glm::rotate(t, r.z, glm::vec3(0, 0, 1));
      t = glm::rotate(t, r.y, glm::vec3(0, 1, 0));
      t = glm::rotate(t, r.x, glm::vec3(1, 0, 0));
    }
    if (obj.contains("scale")) {
      const json& s = obj["scale"];
      t = glm::scale(
          t, s.is_number() ? glm::vec3(number(s, where + ".scale")) : vec3(s, where + ".scale"));
    }
    return t;
  }
};

json parseJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseJsonText(ss.str(), path);  // depth-checked before anything recurses into it
}

bool isGltfPath(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = char(std::tolower(c));
  return ext == ".glb" || ext == ".gltf";
}

// ---- building ----------------------------------------------------------------------------
class Builder {
 public:
  Builder(Scene& scene, const SceneOverrides& ov) : scene_(scene), ov_(ov) {
    reader_.file = scene.path;
  }

  void fromJson(const json& root) {
    if (!root.is_object()) reader_.fail("top level", "a scene is a JSON object");
    if (root.contains("render")) readRender(root["render"]);
    applyOverrides();
    if (root.contains("camera")) readCamera(root["camera"]);
    cameraDeclared_ = root.contains("camera");
    if (root.contains("materials")) {
      const json& mats = root["materials"];
      if (!mats.is_object()) reader_.fail("materials", "expected an object of named materials");
      for (auto it = mats.begin(); it != mats.end(); ++it)
        declareMaterial(it.key(), it.value(), "materials[\"" + it.key() + "\"]");
    }
    if (root.contains("lights")) {
      const json& lights = root["lights"];
      if (!lights.is_array()) reader_.fail("lights", "expected an array");
      for (size_t i = 0; i < lights.size(); ++i)
        readLight(lights[i], "lights[" + std::to_string(i) + "]");
    }
    if (!root.contains("objects") || !root["objects"].is_array() || root["objects"].empty()) {
      if (root.contains("compare"))
        reader_.fail("objects",
                     "this scene's objects are in its \"compare\" variants: use relief compare");
      reader_.fail("objects", "a scene needs a non-empty \"objects\" array");
    }
    const json& objects = root["objects"];
    for (size_t i = 0; i < objects.size(); ++i)
      readObject(objects[i], "objects[" + std::to_string(i) + "]");
    // "compare" holds relief compare's variants (cmd_compare.cpp); other commands skip it.
    warnUnknownKeys(root, kTopLevelKeys, scene_.path + ": top level");
    resolveMaterials();
  }

  void fromGltf(const std::string& path) {
    applyOverrides();
    GltfContent content = loadGltf(path, scene_.resources->searchPaths());
    addGltf(content, glm::mat4(1), gltfMaterialSlots(json::object(), "", content, path));
    if (content.camera) {
      useGltfCamera(*content.camera, glm::mat4(1));
    } else {
      frameCameraOnMeshes();
    }
    // A plain model gets a sun and a sky so it reads without any JSON.
    LightDesc sun;
    sun.type = LightType::Directional;
    sun.direction = glm::normalize(glm::vec3(-0.4f, -1.0f, -0.6f));
    sun.color = Color(2.5f);
    scene_.lights.push_back(sun);
    LightDesc sky;
    sky.type = LightType::Environment;
    sky.color = Color(0.4f, 0.45f, 0.5f);
    scene_.lights.push_back(sky);
    resolveMaterials();
  }

 private:
  void readRender(const json& r) {
    const std::string w = "render";
    if (!r.is_object()) reader_.fail(w, "expected an object");
    auto& s = scene_.render;
    warnUnknownKeys(r, kRenderKeys, scene_.path + ": render");
    s.width = int(reader_.intOr(r, "width", s.width, 1, kMaxSide, w));
    s.height = int(reader_.intOr(r, "height", s.height, 1, kMaxSide, w));
    s.spp = int(reader_.intOr(r, "spp", s.spp, 1, kMaxSpp, w));
    s.maxDepth = int(reader_.intOr(r, "max_depth", s.maxDepth, 1, kMaxDepth, w));
    s.integrator = reader_.stringOr(r, "integrator", s.integrator, w);
    s.filter = reader_.stringOr(r, "filter", s.filter, w);
    s.filterRadius = reader_.numberOr(r, "filter_radius", s.filterRadius, w);
    s.seed = uint32_t(reader_.intOr(r, "seed", s.seed, 0, 0xffffffffLL, w));
    s.dicingRate = reader_.numberOr(r, "dicing_rate", s.dicingRate, w);
    s.hybridDicingRate = reader_.numberOr(r, "hybrid_dicing_rate", s.hybridDicingRate, w);
    s.autoThreshold = reader_.numberOr(r, "auto_threshold", s.autoThreshold, w);
    s.autoCoarseFactor = reader_.numberOr(r, "auto_coarse_factor", s.autoCoarseFactor, w);
    s.dicingMaxDepth = int(reader_.intOr(r, "dicing_max_depth", s.dicingMaxDepth, 0, 30, w));
    s.dicingMaxTriangles =
        int(reader_.intOr(r, "dicing_max_triangles", s.dicingMaxTriangles, 1, 1 << 30, w));
    if (r.contains("shadow_terminator")) {
      const std::string fix = reader_.stringOr(r, "shadow_terminator", "hanika", w);
      if (fix != "hanika" && fix != "none")
        reader_.fail("render.shadow_terminator",
                     "expected \"hanika\" or \"none\", got '" + fix + "'");
      s.shadowTerminator = fix == "none" ? ShadowTerminatorFix::None : ShadowTerminatorFix::Hanika;
    }
    if (r.contains("relief")) {
      reliefChosen_ = true;
      try {
        s.relief = parseReliefMethod(reader_.stringOr(r, "relief", "none", w));
      } catch (const InputError& e) {
        reader_.fail("render.relief", e.what());
      }
    }
  }

  void applyOverrides() {
    auto& s = scene_.render;
    if (ov_.width) s.width = *ov_.width;
    if (ov_.height) s.height = *ov_.height;
    if (ov_.spp) s.spp = *ov_.spp;
    if (ov_.maxDepth) s.maxDepth = *ov_.maxDepth;
    if (ov_.seed) s.seed = *ov_.seed;
    if (ov_.integrator) s.integrator = *ov_.integrator;
    if (ov_.relief) s.relief = *ov_.relief;
    reliefChosen_ = reliefChosen_ || ov_.relief.has_value();
    if (ov_.dicingRate) s.dicingRate = s.hybridDicingRate = *ov_.dicingRate;
    if (ov_.autoThreshold) s.autoThreshold = *ov_.autoThreshold;
    // Absurd sizes are input errors, not allocations that take the machine down.
    if (s.width < 1 || s.height < 1 || s.width > kMaxSide || s.height > kMaxSide ||
        int64_t(s.width) * s.height > (int64_t(1) << 27))
      throw InputError(scene_.path + ": resolution " + std::to_string(s.width) + "x" +
                       std::to_string(s.height) +
                       " is out of range (1..16384 per side, 128 Mpixel total)");
    if (s.spp < 1 || s.spp > kMaxSpp)
      throw InputError(scene_.path + ": spp " + std::to_string(s.spp) +
                       " is out of range (1..1048576)");
    if (s.maxDepth < 1 || s.maxDepth > kMaxDepth)
      throw InputError(scene_.path + ": max_depth must be in 1..1024");
    if (s.integrator != "path" && s.integrator != "whitted")
      throw InputError(scene_.path + ": unknown integrator '" + s.integrator +
                       "' (path or whitted)");
    if (s.filter != "gaussian" && s.filter != "box")
      throw InputError(scene_.path + ": unknown filter '" + s.filter + "' (gaussian or box)");
    // 0 would put every sample at the pixel centre, a huge radius blur the image away.
    if (!(s.filterRadius >= kMinFilterRadius && s.filterRadius <= kMaxFilterRadius))
      throw InputError(scene_.path + ": render.filter_radius " + formatFloat(s.filterRadius) +
                       " is out of range (" + formatFloat(kMinFilterRadius) + ".." +
                       formatFloat(kMaxFilterRadius) + " pixels)");
    if (!(s.dicingRate > 0) || s.dicingRate > 1e4f)
      throw InputError(scene_.path + ": dicing rate must be > 0");
    if (!(s.hybridDicingRate > 0) || s.hybridDicingRate > 1e4f)
      throw InputError(scene_.path + ": hybrid dicing rate must be > 0");
    if (!(s.autoThreshold >= 0) || s.autoThreshold > 1e4f)
      throw InputError(scene_.path + ": render.auto_threshold must be in 0..10000 pixels");
    if (!(s.autoCoarseFactor >= 1) || s.autoCoarseFactor > 1e4f)
      throw InputError(scene_.path + ": render.auto_coarse_factor must be in 1..10000");
    if (s.dicingMaxDepth < 0 || s.dicingMaxDepth > 30)
      throw InputError(scene_.path + ": render.dicing_max_depth must be in 0..30");
    if (s.dicingMaxTriangles < 1 || s.dicingMaxTriangles > (1 << 30))
      throw InputError(scene_.path + ": render.dicing_max_triangles must be in 1..1073741824");
  }

  void readCamera(const json& c) {
    const std::string w = "camera";
    if (!c.is_object()) reader_.fail(w, "expected an object");
    warnUnknownKeys(c, kCameraKeys, scene_.path + ": " + w);
    auto& cam = scene_.camera;
    if (c.contains("position")) cam.position = reader_.vec3(c["position"], w + ".position");
    if (c.contains("look_at")) cam.lookAt = reader_.vec3(c["look_at"], w + ".look_at");
    if (c.contains("up")) cam.up = reader_.vec3(c["up"], w + ".up");
    cam.fovY = reader_.numberOr(c, "fov", cam.fovY, w);
    if (!(cam.fovY > 0.01f && cam.fovY < 179.0f))
      reader_.fail(w + ".fov", "must be in (0, 179) degrees");
    if (glm::length(cam.lookAt - cam.position) < 1e-6f) reader_.fail(w, "position equals look_at");
    if (glm::length(glm::cross(glm::normalize(cam.lookAt - cam.position), cam.up)) < 1e-6f)
      reader_.fail(w, "up is parallel to the view direction");
  }

  void readLight(const json& l, const std::string& w) {
    if (!l.is_object()) reader_.fail(w, "expected an object");
    const std::string type = reader_.stringOr(l, "type", "", w);
    if (auto known = kLightKeys.find(type); known != kLightKeys.end())
      warnUnknownKeys(l, known->second, scene_.path + ": " + w);
    LightDesc d;
    if (type == "point") {
      d.type = LightType::Point;
      d.position = reader_.vec3(l.value("position", json::array({0, 5, 0})), w + ".position");
      d.color = reader_.color(l.value("intensity", json(10.0)), w + ".intensity");
    } else if (type == "directional") {
      d.type = LightType::Directional;
      d.direction = reader_.vec3(l.value("direction", json::array({0, -1, 0})), w + ".direction");
      if (glm::length(d.direction) < 1e-8f) reader_.fail(w + ".direction", "is zero");
      d.direction = glm::normalize(d.direction);
      d.color = reader_.color(l.value("irradiance", json(1.0)), w + ".irradiance");
    } else if (type == "sphere") {
      d.type = LightType::Sphere;
      d.position = reader_.vec3(l.value("center", json::array({0, 5, 0})), w + ".center");
      d.radius = reader_.numberOr(l, "radius", 0.5f, w);
      if (!(d.radius > 0)) reader_.fail(w + ".radius", "must be > 0");
      d.color = reader_.color(l.value("radiance", json(1.0)), w + ".radiance");
    } else if (type == "quad") {
      // A quad light is an emissive two-triangle mesh: one code path for area lights.
      const glm::vec3 corner =
          reader_.vec3(l.value("corner", json::array({-0.5, 3, -0.5})), w + ".corner");
      const glm::vec3 e1 = reader_.vec3(l.value("edge1", json::array({1, 0, 0})), w + ".edge1");
      const glm::vec3 e2 = reader_.vec3(l.value("edge2", json::array({0, 0, 1})), w + ".edge2");
      if (glm::length(glm::cross(e1, e2)) < 1e-10f) reader_.fail(w, "edges are parallel or zero");
      const Color radiance = reader_.color(l.value("radiance", json(1.0)), w + ".radiance");
      Mesh quad;
      quad.name = scene_.path + ": " + w;
      quad.positions = {corner, corner + e1, corner + e1 + e2, corner + e2};
      // Emits toward cross(edge1, edge2): the winding below makes that the front.
      quad.indices = {0, 1, 2, 0, 2, 3};
      quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      const glm::vec3 n = glm::normalize(glm::cross(e1, e2));
      quad.normals = {n, n, n, n};
      const std::string name = "__quad_light_" + std::to_string(scene_.lights.size()) + "_" + w;
      declareMaterial(name,
                      json{{"type", "emissive"},
                           {"radiance", {radiance.x, radiance.y, radiance.z}},
                           {"two_sided", l.value("two_sided", false)}},
                      w);
      quad.material = slotIndex(name);
      addMesh(std::move(quad), glm::mat4(1));
      return;
    } else if (type == "environment") {
      d.type = LightType::Environment;
      d.color = reader_.color(l.value("radiance", json(1.0)), w + ".radiance");
      if (l.contains("scale")) d.color *= reader_.number(l["scale"], w + ".scale");
      d.rotationDeg = reader_.numberOr(l, "rotation", 0.0f, w);
      if (l.contains("file")) {
        d.file = scene_.resources->resolvePath(reader_.stringOr(l, "file", "", w));
        if (!fs::exists(d.file))
          reader_.fail(w + ".file", "environment map '" + d.file + "' does not exist");
      }
    } else {
      reader_.fail(w + ".type", "unknown light type '" + type +
                                    "' (point, directional, sphere, quad, environment)");
    }
    scene_.lights.push_back(d);
  }

  void declareMaterial(const std::string& name, const json& spec, const std::string& where) {
    if (slotByName_.count(name)) reader_.fail(where, "material '" + name + "' declared twice");
    slotByName_[name] = int(scene_.materials.size());
    MaterialSlot slot;
    slot.name = name;
    scene_.materials.push_back(slot);
    specs_.push_back(spec);
    wheres_.push_back(scene_.path + ": " + where);
  }

  int slotIndex(const std::string& name) const {
    auto it = slotByName_.find(name);
    return it == slotByName_.end() ? -1 : it->second;
  }

  // An object's "material" is a name from "materials" or an inline spec.
  int materialFor(const json& obj, const std::string& where) {
    if (!obj.contains("material")) {
      if (slotIndex("__default") < 0)
        declareMaterial("__default", json{{"type", "diffuse"}, {"color", 0.5}}, where);
      return slotIndex("__default");
    }
    const json& m = obj["material"];
    if (m.is_string()) {
      const int i = slotIndex(m.get<std::string>());
      if (i < 0)
        reader_.fail(where + ".material", "no material named '" + m.get<std::string>() + "'");
      return i;
    }
    const std::string name = "__inline_" + where;
    declareMaterial(name, m, where + ".material");
    return slotIndex(name);
  }

  void readObject(const json& o, const std::string& w) {
    if (!o.is_object()) reader_.fail(w, "expected an object");
    const std::string type = reader_.stringOr(o, "type", "", w);
    if (auto shape = kShapeKeys.find(type); shape != kShapeKeys.end()) {
      std::vector<std::string> known = kTransformKeys;
      known.insert(known.end(), shape->second.begin(), shape->second.end());
      warnUnknownKeys(o, known, scene_.path + ": " + w);
    }
    const glm::mat4 toWorld = reader_.transform(o, w);
    const std::string where = scene_.path + ": " + w;
    if (type == "plane" || type == "sphere") {
      Mesh mesh = type == "plane" ? makePlane(o, where) : makeSphere(o, where);
      mesh.name = where + " (" + type + ")";
      mesh.material = materialFor(o, w);
      if (mesh.tangents.empty() && !mesh.uvs.empty()) computeTangentsAveraged(mesh);
      validateMesh(mesh);
      addMesh(std::move(mesh), toWorld);
    } else if (type == "gltf") {
      addGltfObject(o, w, toWorld);
    } else {
      reader_.fail(w + ".type", "unknown object type '" + type + "' (plane, sphere, gltf)");
    }
  }

  // A glTF object: its meshes, its materials (each kept, replaced or given a relief), placed
  // by the object's transform after the up-axis conversion, and on request its camera.
  void addGltfObject(const json& o, const std::string& w, const glm::mat4& toWorld) {
    const std::string file = scene_.resources->resolvePath(reader_.stringOr(o, "file", "", w));
    GltfContent content = loadGltf(file, scene_.resources->searchPaths());
    const glm::mat4 placed = toWorld * upAxisConversion(o, w);
    addGltf(content, placed, gltfMaterialSlots(o, w, content, file));
    if (!o.contains("camera")) return;
    if (!o["camera"].is_boolean())
      reader_.fail(w + ".camera", "expected true or false, got " + quoteJson(o["camera"]));
    if (o["camera"].get<bool>()) lendGltfCamera(content, placed, file, w);
  }

  // "up": "z" turns a Z-up asset (Blender, 3ds Max, CAD exports) into relief's Y-up before the
  // object's own transform: +Z → +Y and +Y → −Z, a −90° turn about X, as Blender's glTF
  // exporter does.
  glm::mat4 upAxisConversion(const json& o, const std::string& w) const {
    const std::string up = reader_.stringOr(o, "up", "y", w);
    if (up == "y") return glm::mat4(1);
    if (up != "z") reader_.fail(w + ".up", "expected \"y\" or \"z\", got '" + up + "'");
    return glm::mat4(glm::vec4(1, 0, 0, 0), glm::vec4(0, 0, -1, 0), glm::vec4(0, 1, 0, 0),
                     glm::vec4(0, 0, 0, 1));
  }

  // "camera": true: the render looks through the asset's first perspective camera, placed as
  // its meshes are. Resolution and aspect stay the render's, as for a plain glTF render.
  void lendGltfCamera(const GltfContent& content, const glm::mat4& placed, const std::string& file,
                      const std::string& w) {
    if (!content.camera) reader_.fail(w + ".camera", file + " has no perspective camera to lend");
    if (cameraDeclared_)
      reader_.fail(w + ".camera", "the scene has a \"camera\" too: keep one of them");
    if (!cameraLender_.empty())
      reader_.fail(w + ".camera", cameraLender_ + " lends the camera already");
    cameraLender_ = w;
    useGltfCamera(*content.camera, placed);
  }

  void useGltfCamera(const GltfCamera& camera, const glm::mat4& placed) {
    scene_.camera.toWorld = rigidCamera(placed * camera.toWorld);
    scene_.camera.fovY = glm::degrees(camera.yfov);
  }

  // The camera keeps its position, view direction and up, without the scale or shear an
  // object's transform may add (which would stretch the image); a rigid matrix is kept as is.
  static glm::mat4 rigidCamera(const glm::mat4& m) {
    const glm::mat3 linear(m);
    const glm::mat3 gram = glm::transpose(linear) * linear;
    float offIdentity = 0;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) offIdentity += std::abs(gram[c][r] - (c == r ? 1.0f : 0.0f));
    if (offIdentity < 1e-5f) return m;
    const glm::vec3 back = glm::normalize(linear[2]);
    const glm::vec3 right = glm::normalize(glm::cross(linear[1], back));
    const glm::vec3 up = glm::cross(back, right);
    return glm::mat4(glm::vec4(right, 0), glm::vec4(up, 0), glm::vec4(back, 0), m[3]);
  }

  // How an object's "materials" names a glTF material: its name, or "#index" (unnamed ones).
  static bool namesGltfMaterial(const std::string& key, const GltfContent& content, size_t i) {
    return (!content.materialNames[i].empty() && key == content.materialNames[i]) ||
           key == "#" + std::to_string(i);
  }

  // Every key of "materials" must name a material of the asset.
  void checkGltfMaterialNames(const json& overrides, const GltfContent& content,
                              const std::string& file, const std::string& w) const {
    for (auto it = overrides.begin(); it != overrides.end(); ++it) {
      bool found = false;
      for (size_t i = 0; i < content.materials.size() && !found; ++i)
        found = namesGltfMaterial(it.key(), content, i);
      if (found) continue;
      std::string names;
      for (size_t i = 0; i < content.materials.size(); ++i)
        names += (i ? ", " : "") + (content.materialNames[i].empty()
                                        ? "#" + std::to_string(i) + " (unnamed)"
                                        : "'" + content.materialNames[i] + "'");
      reader_.fail(w + ".materials", "'" + it.key() + "' is not a material of " + file +
                                         " (its materials: " + (names.empty() ? "none" : names) +
                                         ")");
    }
  }

  // The slot each glTF material of `content` draws with: a "materials" entry for it (a scene
  // material's name, an inline spec, or {"relief": ...} on the asset's own), else the object's
  // "material" (all of them), else the asset's own with the object's "relief" if any (not on
  // emissive materials: a wrapper would hide their light).
  std::vector<int> gltfMaterialSlots(const json& o, const std::string& w,
                                     const GltfContent& content, const std::string& file) {
    const int replaceAll = o.contains("material") ? materialFor(o, w) : -1;
    const json overrides = o.value("materials", json::object());
    if (!overrides.is_object())
      reader_.fail(w + ".materials", "expected an object of glTF material names");
    checkGltfMaterialNames(overrides, content, file, w);
    const json relief = o.value("relief", json());
    const int asset = gltfCount_++;
    std::vector<int> slots(content.materials.size(), -1);
    bool reliefUsed = false;
    for (size_t i = 0; i < content.materials.size(); ++i) {
      const std::string slotName = "__gltf_" + std::to_string(asset) + "_" + std::to_string(i);
      const std::string label = content.materialNames[i].empty()
                                    ? "#" + std::to_string(i)
                                    : "'" + content.materialNames[i] + "'";
      // A plain glTF's messages start with its path already.
      const std::string where =
          w.empty() ? "material " + label : w + " (" + file + ", material " + label + ")";
      const json* entry = nullptr;
      for (auto it = overrides.begin(); it != overrides.end() && !entry; ++it)
        if (namesGltfMaterial(it.key(), content, i)) entry = &it.value();
      if (entry) {
        slots[i] = overrideSlot(*entry, content.materials[i], slotName, where);
      } else if (replaceAll >= 0) {
        slots[i] = replaceAll;
      } else {
        const bool emissive = content.materials[i].value("type", "") == "emissive";
        slots[i] = assetSlot(content.materials[i], emissive ? json() : relief, slotName, where);
        reliefUsed = reliefUsed || (!relief.is_null() && !emissive);
      }
    }
    if (!relief.is_null() && !reliefUsed)
      warnOnce(scene_.path + ": " + w + ".relief: no material of " + file +
               " keeps its own (all replaced, or emissive), so the relief applies to none");
    return slots;
  }

  // A "materials" entry: a scene material's name, an inline spec ("type": ...), or
  // {"relief": {...}}, which keeps the asset's material and adds the relief.
  int overrideSlot(const json& entry, const json& assetSpec, const std::string& slotName,
                   const std::string& where) {
    if (entry.is_string()) {
      const int i = slotIndex(entry.get<std::string>());
      if (i < 0) reader_.fail(where, "no material named '" + entry.get<std::string>() + "'");
      return i;
    }
    if (!entry.is_object())
      reader_.fail(where, "expected a material name, a material spec or {\"relief\": ...}, got " +
                              quoteJson(entry));
    if (entry.contains("type")) {
      declareMaterial(slotName, entry, where);
      return slotIndex(slotName);
    }
    warnUnknownKeys(entry, {"relief"}, scene_.path + ": " + where);
    return assetSlot(assetSpec, entry.value("relief", json()), slotName, where);
  }

  // The asset's own material, with `relief` (null: none) over it: each relief method wraps
  // the asset's spec as it wraps a JSON material.
  int assetSlot(json spec, const json& relief, const std::string& slotName,
                const std::string& where) {
    if (!relief.is_null()) spec["relief"] = relief;
    declareMaterial(slotName, spec, where);
    const int slot = slotIndex(slotName);
    if (relief.is_null()) assetSlots_.insert(slot);
    return slot;
  }

  void addGltf(GltfContent& content, const glm::mat4& toWorld,
               const std::vector<int>& slotOfGltfMaterial) {
    const uint32_t meshBase = uint32_t(scene_.meshes.size());
    for (auto& mesh : content.meshes) {
      mesh.material = mesh.material >= 0 && size_t(mesh.material) < slotOfGltfMaterial.size()
                          ? slotOfGltfMaterial[mesh.material]
                          : materialFor(json::object(), "glTF default");
      // glTF says generated tangents SHOULD follow MikkTSpace.
      if (mesh.tangents.empty() && !mesh.uvs.empty()) computeTangentsMikk(mesh);
      scene_.meshes.push_back(std::move(mesh));
    }
    for (const auto& inst : content.instances)
      scene_.instances.push_back(MeshInstance{meshBase + inst.mesh, toWorld * inst.toWorld});
  }

  void addMesh(Mesh mesh, const glm::mat4& toWorld) {
    scene_.meshes.push_back(std::move(mesh));
    scene_.instances.push_back(MeshInstance{uint32_t(scene_.meshes.size() - 1), toWorld});
  }

  void frameCameraOnMeshes() {
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (const auto& inst : scene_.instances)
      for (const auto& p : scene_.meshes[inst.mesh].positions) {
        const glm::vec3 w = glm::vec3(inst.toWorld * glm::vec4(p, 1));
        lo = glm::min(lo, w);
        hi = glm::max(hi, w);
      }
    if (!(lo.x <= hi.x)) return;
    const glm::vec3 centre = 0.5f * (lo + hi);
    const float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
    auto& cam = scene_.camera;
    cam.fovY = 40;
    cam.lookAt = centre;
    const float dist = radius / std::sin(glm::radians(cam.fovY * 0.5f)) * 1.1f;
    cam.position = centre + glm::normalize(glm::vec3(0.6f, 0.45f, 1.0f)) * dist;
    cam.up = glm::vec3(0, 1, 0);
  }

  // Creates every used material, and its relief-method variant.
  void resolveMaterials() {
    SceneResources& res = *scene_.resources;
    // Declare every material under its own name first, so wrappers can name the material
    // they wrap ("material": "clay") whatever the order.
    std::vector<json> reliefs(scene_.materials.size());
    for (size_t i = 0; i < scene_.materials.size(); ++i) {
      json spec = specs_[i];
      if (spec.is_object() && spec.contains("relief")) {
        reliefs[i] = spec["relief"];
        spec.erase("relief");
      }
      specs_[i] = spec;
      res.declareMaterial(scene_.materials[i].name, spec, wheres_[i]);
    }
    for (size_t i = 0; i < scene_.materials.size(); ++i) {
      MaterialSlot& slot = scene_.materials[i];
      const json& spec = specs_[i];
      const json& relief = reliefs[i];
      slot.base = res.namedMaterial(slot.name, wheres_[i]);
      slot.shaded = slot.base;
      if (relief.is_null()) {
        if (assetSlots_.count(int(i))) applyAuthoredNormalMap(slot, spec, wheres_[i]);
        continue;
      }
      slot.reliefSpec = relief;
      applyRelief(slot, spec, relief, wheres_[i] + ".relief");
    }
    for (auto& slot : extraSlots_) scene_.materials.push_back(std::move(slot));
    extraSlots_.clear();
    skipReliefWithoutUvs();
    openAlphaTextures();
  }

  // Cut-out meshes' alpha textures (the baseColorTexture, opened as colour so its lookups share
  // the colour texture's image; alpha is never decoded), one Texture per spec.
  void openAlphaTextures() {
    std::map<std::string, const Texture*> opened;
    for (auto& mesh : scene_.meshes) {
      MeshAlpha& alpha = mesh.alpha;
      if (!alpha.cutsOut() || alpha.textureSpec.is_null()) continue;
      if (alpha.texCoord != 0)
        warnOnce(mesh.name + ": the alpha texture uses TEXCOORD_" + std::to_string(alpha.texCoord) +
                 "; using TEXCOORD_0");
      const Texture*& texture = opened[alpha.textureSpec.dump()];
      if (!texture)
        texture = scene_.resources->texture(alpha.textureSpec, true, mesh.name + " alpha");
      alpha.texture = texture;
    }
  }

  // A relief needs texture coordinates. A mesh without them gets its material without the
  // relief, so every method renders it alike with the base material (bump would see no UVs,
  // displacement a constant h(0, 0)).
  void skipReliefWithoutUvs() {
    std::map<int, int> plainOf;  // slot with a relief → the same without
    for (auto& mesh : scene_.meshes) {
      if (mesh.material < 0 || !mesh.uvs.empty() || !scene_.materials[mesh.material].height)
        continue;
      warnOnce(mesh.name + ": no texture coordinates, so its material's relief is skipped " +
               "(every relief method renders the base material)");
      auto [it, inserted] = plainOf.try_emplace(mesh.material, -1);
      if (inserted) {
        MaterialSlot plain = scene_.materials[mesh.material];
        plain.name += " (relief skipped: no UVs)";
        plain.shaded = plain.base;
        plain.height = nullptr;
        plain.reliefSpec = json();
        scene_.materials.push_back(std::move(plain));
        it->second = int(scene_.materials.size()) - 1;
      }
      mesh.material = it->second;
    }
  }

  // A glTF material with a normal map and no height: the authored map is its only relief.
  // `none` asked for (--relief none, render.relief, relief compare) is the base without the
  // map; no method asked for renders the asset as authored, map included; `normal` is the
  // map, and every other method too (with a note: there is no height to bump, march or
  // displace), so relief compare shows the map against the base.
  void applyAuthoredNormalMap(MaterialSlot& slot, const json& spec, const std::string& where) {
    if (!spec.is_object() || spec.value("type", "") != "normalmap" || !spec.contains("material"))
      return;
    const Material* authored = slot.base;
    slot.base = scene_.resources->material(spec["material"], where + " (without its normal map)");
    slot.authoredNormalMap = true;
    const ReliefMethod m = scene_.render.relief;
    slot.shaded = m == ReliefMethod::None && reliefChosen_ ? slot.base : authored;
    if (m != ReliefMethod::None && m != ReliefMethod::Normal)
      warnOnce(where + ": a normal map without a height: " + reliefMethodName(m) +
               " renders the authored normal map (nothing to displace; add a \"relief\" with "
               "a height to the object or the material to compare " +
               reliefMethodName(m) + ")");
  }

  void applyRelief(MaterialSlot& slot, const json& baseSpec, const json& relief,
                   const std::string& where) {
    if (!relief.is_object() || !relief.contains("height"))
      throw InputError(where + ": a relief needs {\"height\": ..., \"scale\": ...}");
    json heightSpec = relief["height"];
    if (heightSpec.is_string()) heightSpec = json{{"type", "image"}, {"file", heightSpec}};
    if (!heightSpec.is_object())
      throw InputError(where + ".height: expected a file name or an object");
    heightSpec["scale"] = relief.value("scale", 1.0);
    // Every method uses (h − midlevel)·scale: the height field applies it (textures.h).
    if (relief.contains("midlevel")) {
      if (!relief["midlevel"].is_number())
        throw InputError(where + ".midlevel: expected a number, got " +
                         quoteJson(relief["midlevel"]));
      heightSpec["midlevel"] = relief["midlevel"];
    }
    SceneResources& res = *scene_.resources;
    slot.height = res.height(heightSpec, where + ".height");
    // Per-method plugin options live in sub-objects: "bump": {"difference": "forward"}, ...
    static const std::vector<std::string> known = {
        "height",   "scale", "midlevel", "bump", "normal", "normal_map", "normal_resolution",
        "parallax", "pom",   "hybrid",   "auto"};
    warnUnknownKeys(relief, known, where);
    const json& options = relief;
    // Checked whatever the method, so a misspelt source fails every render alike.
    const NormalMapSource normalSource = normalMapSourceOf(relief, where);
    switch (scene_.render.relief) {
      case ReliefMethod::None:
      case ReliefMethod::Displacement:  // geometry carries the relief; shading is the base's
        return;
      case ReliefMethod::Bump:
      case ReliefMethod::Parallax:
      case ReliefMethod::Pom:
      case ReliefMethod::Hybrid:
      case ReliefMethod::Auto: {
        // Hybrid and auto: the displaced mesh plus bump for what it misses (the bump plugin
        // takes the mesh's share of the height off, ShadingPoint::geometryHeight); their
        // options are bump's, overridden by the relief's "hybrid" or "auto" object.
        const ReliefMethod m = scene_.render.relief;
        const char* plugin = m == ReliefMethod::Parallax ? "parallax"
                             : m == ReliefMethod::Pom    ? "pom"
                                                         : "bump";
        const bool bumpsTheRest = reliefBumpsTheRest(m);
        json wrapper = options.value(bumpsTheRest ? "bump" : plugin, json::object());
        if (bumpsTheRest) wrapper.merge_patch(options.value(reliefMethodName(m), json::object()));
        wrapper["type"] = plugin;
        wrapper["material"] = baseSpec;
        wrapper["height"] = heightSpec;
        slot.shaded = res.material(wrapper, where + " (" + reliefMethodName(m) + ")");
        return;
      }
      case ReliefMethod::Normal: {
        if (normalSource == NormalMapSource::Mesh) {
          applyMeshNormalMaps(int(&slot - scene_.materials.data()), baseSpec, options, where);
          return;
        }
        json wrapper =
            normalMapSpecFromHeight(*slot.height, options, worldLengthPerUv(slot), where);
        wrapper["material"] = baseSpec;
        slot.shaded = res.material(wrapper, where + " (normal, image-space)");
        return;
      }
    }
  }

  // "normal_map": "mesh": one map per mesh that uses material `index`, baked against it. The
  // first mesh keeps the slot; each further one gets a copy of the slot with its own map
  // (added after every material is resolved, so slot references stay valid). Instances of a
  // mesh whose transforms differ by more than a rotation and a translation (a scale, a shear,
  // a mirror) see different slopes, so the mesh is copied per such transform.
  void applyMeshNormalMaps(int index, const json& baseSpec, const json& options,
                           const std::string& where) {
    SceneResources& res = *scene_.resources;
    const HeightField& height = *scene_.materials[index].height;
    bool slotTaken = false;
    const size_t meshCount = scene_.meshes.size();
    for (size_t mi = 0; mi < meshCount; ++mi) {
      // A mesh without UVs has no map to bake; skipReliefWithoutUvs gives it the base.
      if (scene_.meshes[mi].material != index || scene_.meshes[mi].uvs.empty()) continue;
      struct Group {
        glm::mat3 metric;
        bool mirrored;
        std::vector<size_t> instances;
      };
      std::vector<Group> groups;
      for (size_t ii = 0; ii < scene_.instances.size(); ++ii) {
        if (scene_.instances[ii].mesh != mi) continue;
        const glm::mat3 linear(scene_.instances[ii].toWorld);
        const glm::mat3 metric = glm::transpose(linear) * linear;
        const bool mirrored = glm::determinant(linear) < 0;
        auto same = [&](const Group& g) {
          float diff = 0, size = 0;
          for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) {
              diff = std::max(diff, std::abs(metric[c][r] - g.metric[c][r]));
              size = std::max(size, std::abs(g.metric[c][r]));
            }
          return g.mirrored == mirrored && diff <= 1e-5f * size;
        };
        auto it = std::find_if(groups.begin(), groups.end(), same);
        if (it == groups.end()) {
          groups.push_back(Group{metric, mirrored, {}});
          it = groups.end() - 1;
        }
        it->instances.push_back(ii);
      }
      for (size_t g = 0; g < groups.size(); ++g) {
        uint32_t target = uint32_t(mi);
        if (g > 0) {
          Mesh copy = scene_.meshes[mi];
          scene_.meshes.push_back(std::move(copy));
          target = uint32_t(scene_.meshes.size() - 1);
          for (size_t ii : groups[g].instances) scene_.instances[ii].mesh = target;
        }
        const Mesh& mesh = scene_.meshes[target];
        json wrapper = meshNormalMapSpec(height, options, mesh,
                                         scene_.instances[groups[g].instances[0]].toWorld, where);
        wrapper["material"] = baseSpec;
        const Material* shaded = res.material(wrapper, where + " (normal, " + mesh.name + ")");
        if (!slotTaken) {
          scene_.materials[index].shaded = shaded;
          slotTaken = true;
          continue;
        }
        MaterialSlot variant = scene_.materials[index];
        variant.name += " [" + mesh.name + "]";
        variant.shaded = shaded;
        scene_.meshes[target].material = int(scene_.materials.size() + extraSlots_.size());
        extraSlots_.push_back(std::move(variant));
      }
    }
  }

  // sqrt(world area / UV area) over the meshes that use this material: how many scene units
  // one unit of UV spans, which converts heights into normal-map slopes.
  float worldLengthPerUv(const MaterialSlot& slot) const {
    const int index = int(&slot - scene_.materials.data());
    double world = 0, uv = 0;
    for (const auto& inst : scene_.instances) {
      const Mesh& m = scene_.meshes[inst.mesh];
      if (m.material != index || m.uvs.empty()) continue;
      for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const uint32_t a = m.indices[t], b = m.indices[t + 1], c = m.indices[t + 2];
        const glm::vec3 pa = glm::vec3(inst.toWorld * glm::vec4(m.positions[a], 1));
        const glm::vec3 pb = glm::vec3(inst.toWorld * glm::vec4(m.positions[b], 1));
        const glm::vec3 pc = glm::vec3(inst.toWorld * glm::vec4(m.positions[c], 1));
        world += 0.5 * glm::length(glm::cross(pb - pa, pc - pa));
        const glm::vec2 ea = m.uvs[b] - m.uvs[a], eb = m.uvs[c] - m.uvs[a];
        uv += 0.5 * std::abs(ea.x * eb.y - ea.y * eb.x);
      }
    }
    return uv > 0 ? float(std::sqrt(world / uv)) : 1.0f;
  }

  Scene& scene_;
  const SceneOverrides& ov_;
  Reader reader_;
  std::map<std::string, int> slotByName_;
  std::vector<json> specs_;
  std::vector<std::string> wheres_;
  std::vector<MaterialSlot> extraSlots_;  // per-mesh variants of a slot (normal maps)
  int gltfCount_ = 0;
  bool reliefChosen_ = false;    // a relief method was asked for (render.relief, --relief)
  bool cameraDeclared_ = false;  // the scene has a "camera"
  std::string cameraLender_;     // the glTF object whose camera the render uses
  std::set<int> assetSlots_;     // slots holding a glTF material as authored, without relief
};

}  // namespace

Scene loadScene(const std::string& path, const SceneOverrides& overrides) {
  if (path == kDefaultSceneName)  // compiled in: needs no file
    return loadSceneJson(parseJsonText(defaultSceneJson(), path), path, ".", overrides);
  Scene scene;
  scene.path = path;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a folder, not a scene file");
  scene.resources = std::make_unique<SceneResources>(fs::path(path).parent_path().string());
  scene.resources->setSearchPaths(overrides.searchPaths);
  Builder builder(scene, overrides);
  if (isGltfPath(path)) {
    builder.fromGltf(path);
  } else {
    builder.fromJson(parseJsonFile(path));
  }
  if (scene.instances.empty()) throw InputError(path + ": the scene has no geometry");
  return scene;
}

}  // namespace relief

namespace relief {

nlohmann::json readSceneJson(const std::string& path) {
  if (path == kDefaultSceneName) return parseJsonText(defaultSceneJson(), path);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  return parseJsonFile(path);
}

Scene loadSceneJson(const nlohmann::json& root, const std::string& path, const std::string& baseDir,
                    const SceneOverrides& overrides) {
  Scene scene;
  scene.path = path;
  scene.resources = std::make_unique<SceneResources>(baseDir);
  scene.resources->setSearchPaths(overrides.searchPaths);
  Builder builder(scene, overrides);
  builder.fromJson(root);
  if (scene.instances.empty()) throw InputError(path + ": the scene has no geometry");
  return scene;
}

}  // namespace relief

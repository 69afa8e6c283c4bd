#include "study/study_plan.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/glm.hpp>
#include <set>

#include "core/error.h"
#include "core/format.h"
#include "core/json_checks.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

namespace {

// %g without a trailing ".0" fuss, safe in file names ("0.5", "2", "1e-05").
std::string num(double v) {
  return formatString("%g", v);
}

// In expansion order: "scene" first, since it also sets the run's default spp.
const char* kAxes[] = {"scene", "method",    "spp",           "dicing_rate", "step",
                       "fix",   "amplitude", "elevation_deg", "frequency",   "resolution"};

bool isKnownAxis(const std::string& name) {
  for (const char* a : kAxes)
    if (name == a) return true;
  return false;
}

std::string axisList() {
  std::string s;
  for (const char* a : kAxes) s += std::string(s.empty() ? "" : ", ") + a;
  return s;
}

// The index of a scene (relative to the study file) in plan.scenes, reading it on first use.
int addScene(StudyPlan& plan, const std::string& file, const std::string& where) {
  fs::path scene = file;
  if (scene.is_relative()) scene = fs::path(plan.studyPath).parent_path() / scene;
  const std::string resolved = scene.lexically_normal().string();
  for (size_t i = 0; i < plan.scenes.size(); ++i)
    if (plan.scenes[i].path == resolved) return int(i);
  if (scene.extension() != ".json")
    throw InputError(where + ": a study scene must be a relief JSON scene, got " + resolved);
  StudyScene s;
  s.path = resolved;
  s.name = scene.stem().string();
  try {
    s.scene = readSceneJson(resolved);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  if (!s.scene.is_object()) throw InputError(resolved + ": expected a JSON object");
  const json render = s.scene.value("render", json::object());
  s.spp = render.is_object() ? render.value("spp", RenderSettings{}.spp) : RenderSettings{}.spp;
  for (const auto& other : plan.scenes)
    if (other.name == s.name)
      throw InputError(where + ": two study scenes are named '" + s.name +
                       "' (file names must differ: they name the runs)");
  plan.scenes.push_back(std::move(s));
  return int(plan.scenes.size()) - 1;
}

// One axis value, checked: where = "study.json: axes.spp[2]".
void setAxis(StudyPlan& plan, StudyRun& run, const std::string& axis, const json& v,
             const std::string& where) {
  auto number = [&](double lo, double hi, bool loOpen) {
    if (!v.is_number()) throw InputError(where + ": expected a number, got " + quoteJson(v));
    const double x = v.get<double>();
    if (!std::isfinite(x) || x > hi || (loOpen ? x <= lo : x < lo))
      throw InputError(where + ": " + num(x) + " is out of range (" + (loOpen ? "> " : ">= ") +
                       num(lo) + (std::isinf(hi) ? "" : ", <= " + num(hi)) + ")");
    return float(x);
  };
  if (axis == "scene") {
    if (!v.is_string())
      throw InputError(where + ": expected a scene file name, got " + quoteJson(v));
    run.scene = addScene(plan, v.get<std::string>(), where);
    run.sceneSwept = true;
    if (!plan.render.spp) run.spp = plan.scenes[run.scene].spp;
  } else if (axis == "fix") {
    if (!v.is_string() || !plan.fixes.contains(v.get<std::string>())) {
      std::string names;
      for (auto it = plan.fixes.begin(); it != plan.fixes.end(); ++it)
        names += (names.empty() ? "" : ", ") + it.key();
      throw InputError(where + ": " + quoteJson(v) + " is not a fix defined in \"fixes\"" +
                       (names.empty() ? std::string(" (there are none)") : " (" + names + ")"));
    }
    run.fix = v.get<std::string>();
  } else if (axis == "method") {
    if (!v.is_string()) throw InputError(where + ": expected a method name, got " + quoteJson(v));
    try {
      run.method = reliefMethodName(parseReliefMethod(v.get<std::string>()));
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
  } else if (axis == "spp") {
    if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > (1 << 20))
      throw InputError(where + ": spp must be an integer in 1..1048576, got " + quoteJson(v));
    run.spp = v.get<int>();
  } else if (axis == "dicing_rate") {
    run.dicingRate = number(0, 1024, true);
  } else if (axis == "step") {
    run.step = number(0, 1, true);
  } else if (axis == "amplitude") {
    run.amplitude = number(0, 1e6, false);
  } else if (axis == "elevation_deg") {
    run.elevationDeg = number(-90, 90, false);
  } else if (axis == "frequency") {
    run.frequency = number(0, 1e6, true);
  } else if (axis == "resolution") {
    if (!v.is_string()) throw InputError(where + ": expected \"WxH\", got " + quoteJson(v));
    parseResolution(v.get<std::string>(), where);
    run.resolution = v.get<std::string>();
  }
}

// A method axis that does not apply to the run's method is dropped, so e.g. "none" is not
// rendered once per dicing rate.
void dropInapplicable(const StudyPlan& plan, StudyRun& run) {
  if (!reliefDicesGeometry(parseReliefMethod(run.method))) run.dicingRate.reset();
  if (run.method != "bump") run.step.reset();
  if (run.fix) {
    const json& methods = plan.fixes[*run.fix].value("methods", json());
    if (methods.is_array() &&
        std::find(methods.begin(), methods.end(), run.method) == methods.end())
      run.fix.reset();
  }
}

// The relief objects of every material, named or inline in an object.
template <class F>
void forEachRelief(json& scene, F&& f) {
  if (scene.contains("materials") && scene["materials"].is_object())
    for (auto& [name, spec] : scene["materials"].items())
      if (spec.is_object() && spec.contains("relief") && spec["relief"].is_object())
        f(spec["relief"], "materials." + name + ".relief");
  if (scene.contains("objects") && scene["objects"].is_array())
    for (size_t i = 0; i < scene["objects"].size(); ++i) {
      json& obj = scene["objects"][i];
      if (obj.is_object() && obj.contains("material") && obj["material"].is_object() &&
          obj["material"].contains("relief") && obj["material"]["relief"].is_object())
        f(obj["material"]["relief"], "objects[" + std::to_string(i) + "].material.relief");
    }
}

// Scales a height field's frequency: procedural "frequency" (with each type's default when it
// is not written, as in textures/height_fields.cpp), an image's "uv_scale".
void scaleFrequency(json& relief, float factor, const std::string& where) {
  json& h = relief["height"];
  if (h.is_string()) h = json{{"type", "image"}, {"file", h}};
  if (!h.is_object()) throw InputError(where + ".height: expected a file name or an object");
  const std::string type = h.value("type", "image");
  if (type == "image") {
    json s = h.value("uv_scale", json(1.0));
    if (s.is_number()) {
      h["uv_scale"] = s.get<double>() * factor;
    } else if (s.is_array() && s.size() == 2 && s[0].is_number() && s[1].is_number()) {
      h["uv_scale"] = json::array({s[0].get<double>() * factor, s[1].get<double>() * factor});
    } else {
      throw InputError(where + ".height.uv_scale: expected a number or [su, sv]");
    }
  } else if (type == "sines" || type == "bumps" || type == "noise") {
    const double fallback = type == "sines" ? 4.0 : 8.0;
    const json& f = h.value("frequency", json(fallback));
    if (!f.is_number()) throw InputError(where + ".height.frequency: expected a number");
    const double k = f.get<double>() * factor;
    // Noise is periodic only at whole frequencies.
    h["frequency"] = type == "noise" ? json(std::max<int64_t>(1, std::llround(k))) : json(k);
  }  // constant: nothing to scale
}

glm::vec3 vec3Of(const json& j, glm::vec3 fallback, const std::string& where) {
  if (j.is_null()) return fallback;
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": expected [x, y, z]");
  return {j[0].get<float>(), j[1].get<float>(), j[2].get<float>()};
}

// The camera on its vertical circle about look_at: same distance and azimuth, elevation e
// above the horizontal plane through look_at (world up +Y). The up vector is the circle's
// tangent, so looking straight down (e = 90) is well defined.
void setElevation(json& scene, float elevationDeg, const std::string& where) {
  if (!scene.contains("camera")) scene["camera"] = json::object();
  json& cam = scene["camera"];
  if (cam.contains("matrix"))
    throw InputError(where + ".camera: elevation_deg needs position/look_at, not a matrix");
  const CameraSettings defaults;
  const glm::vec3 eye =
      vec3Of(cam.value("position", json()), defaults.position, where + ".camera.position");
  const glm::vec3 at =
      vec3Of(cam.value("look_at", json()), defaults.lookAt, where + ".camera.look_at");
  const glm::vec3 offset = eye - at;
  const float distance = glm::length(offset);
  if (!(distance > 0)) throw InputError(where + ".camera: position equals look_at");
  glm::vec3 azimuth(offset.x, 0, offset.z);
  azimuth = glm::length(azimuth) > 1e-6f * distance ? glm::normalize(azimuth) : glm::vec3(0, 0, 1);
  const float e = glm::radians(elevationDeg);
  const glm::vec3 y(0, 1, 0);
  const glm::vec3 pos = at + distance * (std::cos(e) * azimuth + std::sin(e) * y);
  const glm::vec3 up = -std::sin(e) * azimuth + std::cos(e) * y;
  cam["position"] = {pos.x, pos.y, pos.z};
  cam["look_at"] = {at.x, at.y, at.z};
  cam["up"] = {up.x, up.y, up.z};
}

json overridesJson(const SceneOverrides& o) {
  json j = json::object();
  if (o.width) j["width"] = *o.width;
  if (o.height) j["height"] = *o.height;
  if (o.spp) j["spp"] = *o.spp;
  if (o.maxDepth) j["max_depth"] = *o.maxDepth;
  if (o.seed) j["seed"] = *o.seed;
  if (o.integrator) j["integrator"] = *o.integrator;
  if (o.dicingRate) j["dicing_rate"] = *o.dicingRate;
  return j;
}

}  // namespace

std::pair<int, int> parseResolution(const std::string& text, const std::string& where) {
  int64_t w = 0, h = 0;
  if (!parseIntegerPair(text, "xX", &w, &h) || w < 1 || h < 1 || w > 16384 || h > 16384)
    throw InputError(where + ": expected a resolution WxH (e.g. 240x160), got '" + text + "'");
  return {int(w), int(h)};
}

std::string StudyRun::sceneKey(const StudyPlan& plan) const {
  std::string k;
  auto add = [&](const std::string& part) { k += (k.empty() ? "" : "_") + part; };
  if (sceneSwept) add(plan.scenes.at(scene).name);
  if (amplitude) add("amp" + num(*amplitude));
  if (elevationDeg) add("elev" + num(*elevationDeg));
  if (frequency) add("freq" + num(*frequency));
  if (resolution) add(*resolution);
  return k.empty() ? "base" : k;
}

std::string StudyRun::key(const StudyPlan& plan) const {
  std::string k = method + "_spp" + std::to_string(spp);
  if (dicingRate) k += "_rate" + num(*dicingRate);
  if (step) k += "_step" + num(*step);
  if (fix) k += "_fix-" + *fix;
  return k + "_" + sceneKey(plan);
}

std::string StudyRun::warmUpKey(const StudyPlan& plan) const {
  return method + "|" + fix.value_or("") + "|" + sceneKey(plan);
}

json StudyPlan::fingerprint() const {
  json sceneList = json::array();
  // Canonical paths: a study named by a relative path here and an absolute one on a cluster
  // node (or from another folder) is the same study.
  std::error_code ec;
  for (const auto& s : scenes)
    sceneList.push_back({{"path", fs::weakly_canonical(s.path, ec).string()}, {"scene", s.scene}});
  return json{{"scenes", sceneList},
              {"fixes", fixes},
              {"render", overridesJson(render)},
              {"reference",
               {{"method", reference.method},
                {"spp", reference.spp},
                {"dicing_rate", reference.dicingRate}}}};
}

namespace {

// The study file's object, its "quick" variant merged over it with --quick; unknown keys warn.
json readStudyRoot(const std::string& path, bool quick) {
  json root = readSceneJson(path);  // same parser: line and column in syntax errors
  if (!root.is_object()) throw InputError(path + ": a study is a JSON object");
  if (quick && root.contains("quick")) {
    if (!root["quick"].is_object()) throw InputError(path + ": \"quick\" must be an object");
    root.merge_patch(root["quick"]);
  }
  root.erase("quick");
  for (auto it = root.begin(); it != root.end(); ++it) {
    static const std::set<std::string> known = {"name",  "comment",   "scene", "render",
                                                "fixes", "reference", "axes",  "runs"};
    if (!known.count(it.key())) warnOnce(path + ": unknown study key '" + it.key() + "' (ignored)");
  }
  return root;
}

// "fixes": named patches for the scenes' relief options and render settings.
void readFixes(StudyPlan& plan, const json& root, const std::string& path) {
  if (!root.contains("fixes")) return;
  plan.fixes = root["fixes"];
  if (!plan.fixes.is_object()) throw InputError(path + ": \"fixes\" must be an object");
  for (auto it = plan.fixes.begin(); it != plan.fixes.end(); ++it) {
    const std::string w = path + ": fixes." + it.key();
    if (!it.value().is_object()) throw InputError(w + ": expected an object");
    if (it.key().find_first_of("/\\ ,") != std::string::npos)
      throw InputError(w + ": a fix name cannot hold '/', '\\', ' ' or ','");
    for (auto k = it.value().begin(); k != it.value().end(); ++k)
      if (k.key() != "relief" && k.key() != "render" && k.key() != "methods" &&
          k.key() != "comment")
        throw InputError(w + ": unknown key '" + k.key() +
                         "' (a fix has \"relief\", \"render\", \"methods\")");
  }
}

// "scene" (or the scene axis, or a scene per listed run), relative to the study file.
void readStudyScene(StudyPlan& plan, const json& root, const std::string& path) {
  const json axes = root.value("axes", json::object());
  const bool sceneAxis = axes.is_object() && axes.contains("scene");
  if (root.contains("scene")) {
    if (!root["scene"].is_string())
      throw InputError(path + ": \"scene\" must be a scene file name");
    addScene(plan, root["scene"].get<std::string>(), path + ": scene");
  } else if (!sceneAxis && !root.contains("runs")) {
    throw InputError(path + ": a study needs \"scene\": \"<scene file>\" (or a scene axis)");
  }
}

// "render": the study's defaults, over each scene's. Sets plan.render.
void readRenderDefaults(StudyPlan& plan, const json& root, const std::string& path) {
  if (!root.contains("render")) return;
  const json& r = root["render"];
  const std::string w = path + ": render";
  if (!r.is_object()) throw InputError(w + ": expected an object");
  for (auto it = r.begin(); it != r.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    if (k == "res") {
      if (!v.is_string()) throw InputError(w + ".res: expected \"WxH\"");
      std::tie(plan.render.width, plan.render.height) =
          parseResolution(v.get<std::string>(), w + ".res");
    } else if (k == "spp" || k == "max_depth" || k == "seed") {
      if (!v.is_number_integer() || v.get<int64_t>() < (k == "seed" ? 0 : 1) ||
          v.get<int64_t>() > 0xffffffffLL)
        throw InputError(w + "." + k + ": expected a positive integer, got " + quoteJson(v));
      if (k == "spp") plan.render.spp = v.get<int>();
      if (k == "max_depth") plan.render.maxDepth = v.get<int>();
      if (k == "seed") plan.render.seed = v.get<uint32_t>();
    } else if (k == "integrator") {
      if (!v.is_string() || (v != "path" && v != "whitted"))
        throw InputError(w + ".integrator: expected \"path\" or \"whitted\"");
      plan.render.integrator = v.get<std::string>();
    } else if (k == "dicing_rate") {
      if (!v.is_number() || !(v.get<double>() > 0))
        throw InputError(w + ".dicing_rate: expected a positive number");
      plan.render.dicingRate = v.get<float>();
    } else {
      warnOnce(w + ": unknown key '" + k + "' (ignored)");
    }
  }
}

// "reference": the method, spp and dicing rate every run is scored against.
void readReference(StudyPlan& plan, const json& root, const std::string& path) {
  if (!root.contains("reference")) return;
  const json& r = root["reference"];
  const std::string w = path + ": reference";
  if (!r.is_object()) throw InputError(w + ": expected an object");
  StudyRun probe;
  if (r.contains("method")) {
    setAxis(plan, probe, "method", r["method"], w + ".method");
    plan.reference.method = probe.method;
  }
  if (r.contains("spp")) {
    setAxis(plan, probe, "spp", r["spp"], w + ".spp");
    plan.reference.spp = probe.spp;
  }
  if (r.contains("dicing_rate")) {
    setAxis(plan, probe, "dicing_rate", r["dicing_rate"], w + ".dicing_rate");
    plan.reference.dicingRate = *probe.dicingRate;
  }
}

void noteSwept(StudyPlan& plan, const std::string& axis) {
  if (std::find(plan.sweptAxes.begin(), plan.sweptAxes.end(), axis) == plan.sweptAxes.end())
    plan.sweptAxes.push_back(axis);
}

// "runs": the listed runs only, each `base` with its own axis values.
std::vector<StudyRun> listedRuns(StudyPlan& plan, const json& list, const StudyRun& base,
                                 const std::string& path) {
  if (!list.is_array() || list.empty())
    throw InputError(path + ": \"runs\" must be a non-empty list of runs");
  std::vector<StudyRun> runs;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string w = path + ": runs[" + std::to_string(i) + "]";
    if (!list[i].is_object()) throw InputError(w + ": expected an object");
    StudyRun run = base;
    for (auto it = list[i].begin(); it != list[i].end(); ++it)
      if (!isKnownAxis(it.key()))
        throw InputError(w + ": unknown axis '" + it.key() + "' (axes: " + axisList() + ")");
    for (const char* axis : kAxes) {  // "scene" first: it sets the default spp
      if (!list[i].contains(axis)) continue;
      const auto it = list[i].find(axis);
      setAxis(plan, run, it.key(), it.value(), w + "." + it.key());
      noteSwept(plan, it.key());
    }
    if (run.scene < 0)
      throw InputError(w + ": no scene (give \"scene\" in the study or in the run)");
    runs.push_back(run);
  }
  return runs;
}

// Every combination of the axes' values (every method when "method" is not swept).
std::vector<StudyRun> axisRuns(StudyPlan& plan, json axes, const StudyRun& base,
                               const std::string& path) {
  if (!axes.contains("method")) {
    axes["method"] = json::array();
    for (ReliefMethod m : allReliefMethods()) axes["method"].push_back(reliefMethodName(m));
  }
  std::vector<StudyRun> runs = {base};
  for (const char* axis : kAxes) {  // JSON objects do not keep their order; this one is fixed
    if (!axes.contains(axis)) continue;
    const json& values = axes[axis];
    noteSwept(plan, axis);
    std::vector<StudyRun> next;
    for (const StudyRun& partial : runs)
      for (size_t i = 0; i < values.size(); ++i) {
        StudyRun run = partial;
        setAxis(plan, run, axis, values[i],
                path + ": axes." + axis + "[" + std::to_string(i) + "]");
        next.push_back(run);
      }
    runs = std::move(next);
    if (runs.size() > 100000) throw InputError(path + ": more than 100000 runs");
  }
  return runs;
}

// The runs of the study: the listed ones, or every combination of the axes.
std::vector<StudyRun> expandRuns(StudyPlan& plan, const json& root, const std::string& path) {
  StudyRun base;
  base.method = "none";
  base.scene = plan.scenes.empty() ? -1 : 0;  // -1: each run names its scene
  base.spp = plan.render.spp ? *plan.render.spp
                             : (plan.scenes.empty() ? RenderSettings{}.spp : plan.scenes[0].spp);
  const json axes = root.value("axes", json::object());
  if (!axes.is_object()) throw InputError(path + ": \"axes\" must be an object");
  for (auto it = axes.begin(); it != axes.end(); ++it) {
    if (!isKnownAxis(it.key()))
      throw InputError(path + ": unknown axis '" + it.key() + "' (axes: " + axisList() + ")");
    if (!it.value().is_array() || it.value().empty())
      throw InputError(path + ": axes." + it.key() + ": expected a non-empty list of values");
  }
  return root.contains("runs") ? listedRuns(plan, root["runs"], base, path)
                               : axisRuns(plan, axes, base, path);
}

// Drops inapplicable settings, merges duplicates, and groups the runs by scene variant (each
// variant's reference is rendered once, just before its runs).
void addRuns(StudyPlan& plan, std::vector<StudyRun> runs) {
  std::vector<std::string> sceneOrder;
  std::set<std::string> seen;
  for (StudyRun& run : runs) {
    dropInapplicable(plan, run);
    if (!seen.insert(run.key(plan)).second) continue;
    const std::string sk = run.sceneKey(plan);
    if (std::find(sceneOrder.begin(), sceneOrder.end(), sk) == sceneOrder.end())
      sceneOrder.push_back(sk);
    plan.runs.push_back(run);
  }
  std::stable_sort(plan.runs.begin(), plan.runs.end(), [&](const StudyRun& a, const StudyRun& b) {
    return std::find(sceneOrder.begin(), sceneOrder.end(), a.sceneKey(plan)) <
           std::find(sceneOrder.begin(), sceneOrder.end(), b.sceneKey(plan));
  });
}

// A scene without relief has nothing to compare: an error, not a silent no-op.
void requireRelief(const StudyPlan& plan) {
  for (const auto& scene : plan.scenes) {
    bool anyRelief = false;
    json probe = scene.scene;
    forEachRelief(probe, [&](json&, const std::string&) { anyRelief = true; });
    if (!anyRelief)
      throw InputError(scene.path +
                       ": no material has a \"relief\", so a study has nothing to compare");
  }
}

}  // namespace

StudyPlan loadStudy(const std::string& path, bool quick) {
  StudyPlan plan;
  plan.studyPath = path;
  plan.quick = quick;
  const json root = readStudyRoot(path, quick);
  plan.name = root.value("name", fs::path(path).stem().string());
  readFixes(plan, root, path);
  readStudyScene(plan, root, path);
  readRenderDefaults(plan, root, path);
  readReference(plan, root, path);
  addRuns(plan, expandRuns(plan, root, path));
  requireRelief(plan);
  return plan;
}

json sceneVariant(const json& scene, const StudyRun& run, const std::string& where) {
  json s = scene;
  forEachRelief(s, [&](json& relief, const std::string& w) {
    if (run.amplitude) {
      const json& scale = relief.value("scale", json(1.0));
      if (!scale.is_number()) throw InputError(where + ": " + w + ".scale: expected a number");
      relief["scale"] = scale.get<double>() * *run.amplitude;
    }
    if (run.frequency) scaleFrequency(relief, *run.frequency, where + ": " + w);
    if (run.step) {
      if (!relief.contains("bump") || !relief["bump"].is_object()) relief["bump"] = json::object();
      relief["bump"]["step"] = *run.step;
    }
  });
  if (run.elevationDeg) setElevation(s, *run.elevationDeg, where);
  return s;
}

json runScene(const StudyPlan& plan, const StudyRun& run, bool forReference) {
  const StudyScene& scene = plan.scenes.at(run.scene);
  StudyRun variant = run;
  if (forReference) variant.step.reset();
  json s = sceneVariant(scene.scene, variant, plan.studyPath + " (" + scene.name + ")");
  if (run.fix && !forReference) {
    const json& fix = plan.fixes[*run.fix];
    if (fix.contains("relief"))
      forEachRelief(s,
                    [&](json& relief, const std::string&) { relief.merge_patch(fix["relief"]); });
    if (fix.contains("render")) {
      if (!s.contains("render")) s["render"] = json::object();
      s["render"].merge_patch(fix["render"]);
    }
  }
  return s;
}

SceneOverrides runOverrides(const StudyPlan& plan, const StudyRun& run) {
  SceneOverrides o = plan.render;
  if (run.resolution) {
    const auto [w, h] = parseResolution(*run.resolution, plan.studyPath);
    o.width = w;
    o.height = h;
  }
  o.spp = run.spp;
  o.relief = parseReliefMethod(run.method);
  // The study's default "dicing_rate" is displacement's; hybrid keeps its own coarse rate
  // (render.hybrid_dicing_rate) unless the dicing_rate axis sweeps it.
  if (o.relief == ReliefMethod::Hybrid) o.dicingRate.reset();
  if (run.dicingRate) o.dicingRate = *run.dicingRate;
  return o;
}

SceneOverrides referenceOverrides(const StudyPlan& plan, const StudyRun& run) {
  StudyRun ref = run;
  ref.method = plan.reference.method;
  ref.spp = plan.reference.spp;
  ref.dicingRate = plan.reference.dicingRate;
  ref.step.reset();
  ref.fix.reset();
  SceneOverrides o = runOverrides(plan, ref);
  if (plan.reference.method != "displacement") o.dicingRate.reset();
  return o;
}

}  // namespace relief

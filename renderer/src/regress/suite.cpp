// Suite files (see suite.h and tests/regression/README.md): strict parsing with messages that
// name the file and the case, includes, named and inline scenes, merge patches, and the hash
// that tells a reference which scene it was made from.
#include "regress/suite.h"

#include <fnmatch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/hash.h"
#include "core/json_checks.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::regress {

namespace {

const std::set<std::string> kSuiteKeys = {"name",     "description", "comment",     "include",
                                          "defaults", "tolerance",   "perf_factor", "perf_slack",
                                          "scenes",   "cases"};
const std::set<std::string> kSettingKeys = {"res",    "spp",       "seed",        "integrator",
                                            "relief", "max_depth", "dicing_rate", "replicas"};
const std::set<std::string> kCaseOnlyKeys = {"name",  "description", "comment",     "scene",
                                             "patch", "tolerance",   "perf_factor", "perf_slack"};
const std::set<std::string> kToleranceKeys = {"mode",
                                              "alpha",
                                              "correction",
                                              "pass_fraction",
                                              "sigma_floor",
                                              "tiles",
                                              "mean_tolerance",
                                              "noise_factor",
                                              "coverage_mismatches",
                                              "surface_mismatches",
                                              "fail",
                                              "failpercent",
                                              "hardfail",
                                              "comment"};

std::string joinKeys(const std::set<std::string>& keys) {
  std::string s;
  for (const auto& k : keys) s += (s.empty() ? "" : ", ") + k;
  return s;
}

void checkKeys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  for (const auto& [key, value] : j.items())
    if (!allowed.count(key))
      throw InputError(where + ": unknown key \"" + key + "\" (known: " + joinKeys(allowed) + ")");
}

double numberIn(const json& j, const std::string& key, double lo, double hi,
                const std::string& where) {
  const json& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw InputError(where + ": \"" + key + "\" must be a number, got " + quoteJson(v));
  const double x = v.get<double>();
  if (x < lo || x > hi) {
    std::ostringstream ss;
    ss << where << ": \"" << key << "\" must be in [" << lo << ", " << hi << "], got " << x;
    throw InputError(ss.str());
  }
  return x;
}

int64_t integerIn(const json& j, const std::string& key, int64_t lo, int64_t hi,
                  const std::string& where) {
  const json& v = j.at(key);
  if (!v.is_number_integer() && !v.is_number_unsigned())
    throw InputError(where + ": \"" + key + "\" must be an integer, got " + quoteJson(v));
  // Unsigned first: get<int64_t> would turn 2^64 - 1 into -1.
  const bool inRange = v.is_number_unsigned()
                           ? v.get<uint64_t>() <= uint64_t(std::max<int64_t>(hi, 0)) &&
                                 int64_t(v.get<uint64_t>()) >= lo
                           : v.get<int64_t>() >= lo && v.get<int64_t>() <= hi;
  if (!inRange)
    throw InputError(where + ": \"" + key + "\" must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got " + quoteJson(v));
  return v.get<int64_t>();
}

std::string stringOf(const json& j, const std::string& key, const std::string& where) {
  const json& v = j.at(key);
  if (!v.is_string()) throw InputError(where + ": \"" + key + "\" must be a string");
  return v.get<std::string>();
}

// The render settings a suite's "defaults" or a case may give.
struct Settings {
  std::optional<int> width, height, spp, maxDepth, replicas;
  std::optional<uint32_t> seed;
  std::optional<std::string> integrator, relief;
  std::optional<float> dicingRate;

  void read(const json& j, const std::string& where) {
    if (j.contains("res")) {
      const std::string res = stringOf(j, "res", where);
      int64_t w = 0, h = 0;
      if (!parseIntegerPair(res, "xX", &w, &h) || w < 1 || h < 1 || w > 4096 || h > 4096)
        throw InputError(where + ": \"res\" must be WxH (e.g. 96x96, at most 4096), got \"" + res +
                         "\"");
      width = int(w);
      height = int(h);
    }
    if (j.contains("spp")) spp = int(integerIn(j, "spp", 2, 1 << 20, where));
    if (j.contains("seed"))
      seed = uint32_t(integerIn(j, "seed", 0, int64_t(kReferenceSeedBase) - 1, where));
    if (j.contains("integrator")) {
      integrator = stringOf(j, "integrator", where);
      if (*integrator != "path" && *integrator != "whitted")
        throw InputError(where + ": \"integrator\" must be \"path\" or \"whitted\", got \"" +
                         *integrator + "\"");
    }
    if (j.contains("relief")) {
      relief = stringOf(j, "relief", where);
      try {
        parseReliefMethod(*relief);
      } catch (const InputError& e) {
        throw InputError(where + ": " + e.what());
      }
    }
    if (j.contains("max_depth")) maxDepth = int(integerIn(j, "max_depth", 1, 1000, where));
    if (j.contains("dicing_rate")) dicingRate = float(numberIn(j, "dicing_rate", 1e-3, 1e3, where));
    if (j.contains("replicas")) replicas = int(integerIn(j, "replicas", 4, 1024, where));
  }
  void over(const Settings& base) {
    if (!width) width = base.width;
    if (!height) height = base.height;
    if (!spp) spp = base.spp;
    if (!maxDepth) maxDepth = base.maxDepth;
    if (!replicas) replicas = base.replicas;
    if (!seed) seed = base.seed;
    if (!integrator) integrator = base.integrator;
    if (!relief) relief = base.relief;
    if (!dicingRate) dicingRate = base.dicingRate;
  }
};

bool validCaseName(const std::string& name) {
  if (name.empty() || name.size() > 100 || name[0] == '.') return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      return false;
  return true;
}

std::string readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Files the scene names (any string that is a regular file relative to its folder), hashed by
// content so an edited texture counts as a changed scene.
void appendNamedFiles(const json& j, const fs::path& baseDir, std::string& bytes) {
  if (j.is_object() || j.is_array()) {
    for (const auto& item : j) appendNamedFiles(item, baseDir, bytes);
    return;
  }
  if (!j.is_string()) return;
  const std::string s = j.get<std::string>();
  if (s.empty() || s.size() > 1000) return;
  std::error_code ec;
  const fs::path file = baseDir / s;
  if (!fs::is_regular_file(file, ec)) return;
  bytes += "\nfile:" + s + "\n" + readBytes(file);
}

Suite loadSuiteFile(const std::string& path, std::vector<std::string>& including);

// The cases of the suite files `root` includes, appended to `suite` in include order.
void includeSuites(Suite& suite, const json& root, const std::string& path,
                   std::vector<std::string>& including) {
  if (!root.contains("include")) return;
  const fs::path dir = fs::path(path).parent_path();
  const json& inc = root["include"];
  if (!inc.is_array()) throw InputError(path + ": \"include\" must be a list of suite files");
  for (const auto& item : inc) {
    if (!item.is_string()) throw InputError(path + ": \"include\" entries must be file names");
    const std::string other = (dir / item.get<std::string>()).lexically_normal().string();
    Suite sub = loadSuiteFile(other, including);
    for (auto& c : sub.cases) suite.cases.push_back(std::move(c));
  }
}

// What a suite file gives each case it declares, unless the case says otherwise.
struct SuiteDefaults {
  fs::path dir;  // the suite file's folder: scene files are relative to it
  Settings settings;
  Tolerance tolerance;
  double perfFactor = 2.0, perfSlack = 0.05;
  std::map<std::string, json> namedScenes;
};

SuiteDefaults readSuiteDefaults(const json& root, const std::string& path) {
  SuiteDefaults d;
  d.dir = fs::path(path).parent_path();
  if (root.contains("defaults")) {
    checkKeys(root["defaults"], kSettingKeys, path + ": defaults");
    d.settings.read(root["defaults"], path + ": defaults");
  }
  if (root.contains("tolerance"))
    d.tolerance = parseTolerance(root["tolerance"], d.tolerance, path + ": tolerance");
  if (root.contains("perf_factor")) d.perfFactor = numberIn(root, "perf_factor", 1, 1e6, path);
  if (root.contains("perf_slack")) d.perfSlack = numberIn(root, "perf_slack", 0, 1e6, path);
  if (root.contains("scenes")) {
    if (!root["scenes"].is_object())
      throw InputError(path + ": \"scenes\" must be an object of named scenes");
    for (const auto& [name, scene] : root["scenes"].items()) {
      if (!scene.is_object() && !scene.is_string())
        throw InputError(path + ": scenes/" + name + ": expected a scene object or a file name");
      d.namedScenes[name] = scene;
    }
  }
  return d;
}

// The case's scene: a named scene of the suite, a JSON scene file, or inline; then its patch.
void readCaseScene(RegressionCase& rc, const json& c, const std::string& path,
                   const std::string& where, const SuiteDefaults& d) {
  if (!c.contains("scene")) throw InputError(where + ": a case needs a \"scene\"");
  json sceneSpec = c["scene"];
  std::string inlineLabel = path + "#cases/" + rc.name;
  if (sceneSpec.is_string() && d.namedScenes.count(sceneSpec.get<std::string>())) {
    inlineLabel = path + "#scenes/" + sceneSpec.get<std::string>();
    sceneSpec = d.namedScenes.at(sceneSpec.get<std::string>());
  }
  if (sceneSpec.is_string()) {
    const fs::path file = (d.dir / sceneSpec.get<std::string>()).lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      throw InputError(where + ": scene " + file.string() +
                       ": no such file (and no scene of that name in \"scenes\")");
    if (file.extension() != ".json")
      throw InputError(where + ": scene " + file.string() +
                       ": suites take JSON scenes (wrap a glTF file in an inline scene)");
    rc.scene = readSceneJson(file.string());
    rc.sceneLabel = file.string();
    rc.sceneBaseDir = file.parent_path().string();
  } else if (sceneSpec.is_object()) {
    rc.scene = sceneSpec;
    rc.sceneLabel = inlineLabel;
    rc.sceneBaseDir = d.dir.string();
  } else {
    throw InputError(where + ": \"scene\" must be a scene object, a scene file or a name");
  }
  if (c.contains("patch")) {
    if (!c["patch"].is_object()) throw InputError(where + ": \"patch\" must be an object");
    rc.scene.merge_patch(c["patch"]);
  }
  if (!rc.scene.is_object()) throw InputError(where + ": the scene is not a JSON object");
}

// The settings of the scene's "render" block, over relief's own.
Settings sceneSettings(const json& scene, const std::string& where) {
  Settings fromScene;
  const RenderSettings builtin;
  const json render = scene.value("render", json::object());
  try {
    fromScene.width = render.value("width", builtin.width);
    fromScene.height = render.value("height", builtin.height);
    fromScene.spp = render.value("spp", builtin.spp);
    fromScene.maxDepth = render.value("max_depth", builtin.maxDepth);
    fromScene.integrator = render.value("integrator", builtin.integrator);
    fromScene.relief = render.value("relief", std::string(reliefMethodName(builtin.relief)));
    fromScene.seed = render.value("seed", builtin.seed);
  } catch (const json::exception& e) {
    throw InputError(where + ": the scene's \"render\" settings: " + e.what());
  }
  fromScene.replicas = 16;
  return fromScene;
}

// Settings: the case's, over the suite's defaults, over the scene's "render", over relief's.
void readCaseSettings(RegressionCase& rc, const json& c, const std::string& where,
                      const SuiteDefaults& d) {
  Settings s;
  s.read(c, where);
  s.over(d.settings);
  s.over(sceneSettings(rc.scene, where));
  if (*s.spp < 2)
    throw InputError(where + ": spp must be at least 2 (a variance needs two samples)");
  rc.width = *s.width;
  rc.height = *s.height;
  rc.spp = *s.spp;
  rc.maxDepth = *s.maxDepth;
  rc.seed = *s.seed;
  rc.integrator = *s.integrator;
  rc.relief = *s.relief;
  rc.replicas = *s.replicas;
  rc.overrides.width = rc.width;
  rc.overrides.height = rc.height;
  rc.overrides.spp = rc.spp;
  rc.overrides.maxDepth = rc.maxDepth;
  rc.overrides.integrator = rc.integrator;
  rc.overrides.relief = parseReliefMethod(rc.relief);
  rc.overrides.seed = rc.seed;
  if (s.dicingRate) rc.overrides.dicingRate = *s.dicingRate;
}

// Case `index` of the suite file `path`; `suite` holds the cases before it (names are unique).
RegressionCase parseCase(const json& c, int index, const std::string& path, const SuiteDefaults& d,
                         const Suite& suite) {
  std::string where = path + ": cases[" + std::to_string(index) + "]";
  std::set<std::string> caseKeys = kSettingKeys;
  caseKeys.insert(kCaseOnlyKeys.begin(), kCaseOnlyKeys.end());
  checkKeys(c, caseKeys, where);
  if (!c.contains("name")) throw InputError(where + ": a case needs a \"name\"");
  RegressionCase rc;
  rc.name = stringOf(c, "name", where);
  where = path + ": case '" + rc.name + "'";
  if (!validCaseName(rc.name))
    throw InputError(where + ": names use letters, digits, '-', '_' and '.' (they name files)");
  for (const auto& other : suite.cases)
    if (other.name == rc.name)
      throw InputError(where + ": the name is used twice (also in " + other.suiteFile + ")");
  rc.suiteFile = path;
  if (c.contains("description")) rc.description = stringOf(c, "description", where);
  readCaseScene(rc, c, path, where, d);
  readCaseSettings(rc, c, where, d);
  rc.tolerance = d.tolerance;
  if (c.contains("tolerance"))
    rc.tolerance = parseTolerance(c["tolerance"], d.tolerance, where + ": tolerance");
  rc.perfFactor =
      c.contains("perf_factor") ? numberIn(c, "perf_factor", 1, 1e6, where) : d.perfFactor;
  rc.perfSlack = c.contains("perf_slack") ? numberIn(c, "perf_slack", 0, 1e6, where) : d.perfSlack;
  // The hash a reference records: the scene, the settings and the files the scene names.
  std::string bytes = rc.scene.dump() + "\n" + rc.settings().dump();
  appendNamedFiles(rc.scene, rc.sceneBaseDir, bytes);
  rc.hash = hashHex(bytes);
  return rc;
}

void parseInto(Suite& suite, const json& root, const std::string& path,
               std::vector<std::string>& including) {
  checkKeys(root, kSuiteKeys, path);
  if (root.contains("name")) suite.name = stringOf(root, "name", path);
  if (root.contains("description")) suite.description = stringOf(root, "description", path);
  includeSuites(suite, root, path, including);
  const SuiteDefaults defaults = readSuiteDefaults(root, path);
  if (!root.contains("cases") || !root["cases"].is_array())
    throw InputError(path + ": \"cases\" must be a list");
  int index = 0;
  for (const auto& c : root["cases"])
    suite.cases.push_back(parseCase(c, index++, path, defaults, suite));
}

Suite loadSuiteFile(const std::string& path, std::vector<std::string>& including) {
  const std::string canonical = fs::weakly_canonical(path).string();
  for (const auto& p : including)
    if (p == canonical) throw InputError(path + ": includes itself (through \"include\")");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": no such suite file");
  including.push_back(canonical);
  const json root = readSceneJson(path);
  Suite suite;
  suite.path = path;
  suite.name = fs::path(path).stem().string();
  parseInto(suite, root, path, including);
  including.pop_back();
  return suite;
}

}  // namespace

std::string hashHex(const std::string& bytes) {
  return hex64(fnv1a64(bytes, kStoredHashBasis));
}

Tolerance parseTolerance(const json& j, const Tolerance& base, const std::string& where) {
  checkKeys(j, kToleranceKeys, where);
  Tolerance t = base;
  if (j.contains("mode")) {
    const std::string mode = stringOf(j, "mode", where);
    if (mode == "statistical")
      t.mode = Tolerance::Mode::Statistical;
    else if (mode == "absolute")
      t.mode = Tolerance::Mode::Absolute;
    else
      throw InputError(where + ": \"mode\" must be \"statistical\" or \"absolute\", got \"" + mode +
                       "\"");
  }
  if (j.contains("alpha")) t.alpha = numberIn(j, "alpha", 1e-300, 0.5, where);
  if (j.contains("correction")) {
    const std::string c = stringOf(j, "correction", where);
    if (c == "sidak")
      t.correction = Correction::Sidak;
    else if (c == "bonferroni")
      t.correction = Correction::Bonferroni;
    else
      throw InputError(where + ": \"correction\" must be \"sidak\" or \"bonferroni\", got \"" + c +
                       "\"");
  }
  if (j.contains("pass_fraction")) t.passFraction = numberIn(j, "pass_fraction", 0, 1, where);
  if (j.contains("sigma_floor")) t.sigmaFloor = numberIn(j, "sigma_floor", 0, 1e3, where);
  if (j.contains("tiles")) t.tiles = int(integerIn(j, "tiles", 1, 256, where));
  if (j.contains("mean_tolerance")) t.meanTolerance = numberIn(j, "mean_tolerance", 0, 1e6, where);
  if (j.contains("noise_factor")) t.noiseFactor = numberIn(j, "noise_factor", 1, 1e6, where);
  if (j.contains("coverage_mismatches"))
    t.coverageMismatches = integerIn(j, "coverage_mismatches", 0, int64_t(1) << 40, where);
  if (j.contains("surface_mismatches"))
    t.surfaceMismatches = integerIn(j, "surface_mismatches", 0, int64_t(1) << 40, where);
  if (j.contains("fail")) t.fail = numberIn(j, "fail", 0, 1e30, where);
  if (j.contains("failpercent")) t.failPercent = numberIn(j, "failpercent", 0, 100, where);
  if (j.contains("hardfail")) t.hardFail = numberIn(j, "hardfail", 0, 1e30, where);
  return t;
}

json RegressionCase::settings() const {
  json s{{"width", width},           {"height", height}, {"spp", spp},
         {"integrator", integrator}, {"relief", relief}, {"max_depth", maxDepth},
         {"replicas", replicas}};
  if (overrides.dicingRate) s["dicing_rate"] = *overrides.dicingRate;
  return s;
}

Scene RegressionCase::load(uint32_t renderSeed) const {
  SceneOverrides o = overrides;
  o.seed = renderSeed;
  return loadSceneJson(scene, sceneLabel, sceneBaseDir, o);
}

bool matchesFilter(const std::string& caseName, const std::string& filter) {
  if (filter.empty()) return true;
  std::stringstream ss(filter);
  std::string pattern;
  while (std::getline(ss, pattern, ','))
    if (!pattern.empty() && fnmatch(pattern.c_str(), caseName.c_str(), 0) == 0) return true;
  return false;
}

Suite loadSuite(const std::string& path) {
  std::vector<std::string> including;
  Suite suite = loadSuiteFile(path, including);
  if (suite.cases.empty()) throw InputError(path + ": the suite has no cases");
  return suite;
}

}  // namespace relief::regress

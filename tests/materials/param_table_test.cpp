// The parameter table each plugin exports (PluginInfo::paramGroups, which `relief plugins
// --doc` prints and each plugin's doc block refers to) against what the plugin really reads:
// a Params that records every key create() asks about, has() included, must find the table
// naming exactly those keys; and each plugin's scene example must use only documented keys
// and create without an error or a warning.
#include <gtest/gtest.h>
#include <relief/plugin.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "plugins/plugin_doc.h"
#include "support/bsdf_harness.h"

namespace relief::test {
namespace {

using nlohmann::json;

const std::vector<std::string> kShippedPlugins = {"bump",     "conductor", "dielectric", "diffuse",
                                                  "emissive", "gltf_pbr",  "normalmap",  "parallax",
                                                  "plastic",  "pom"};

// Every plugin module in the build tree's plugin folder: the shipped ones and any added later.
std::vector<std::string> builtPlugins() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(RELIEF_TEST_PLUGIN_DIR, ec))
    if (entry.path().extension() == ".so") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

class ConstantTexture final : public Texture {
 public:
  explicit ConstantTexture(const Color& c) : value_(c, 1.0f) {}
  vec4 eval(const vec2&, const vec2&, const vec2&) const override { return value_; }
  bool isConstant() const override { return true; }

 private:
  vec4 value_;
};

class FlatHeight final : public HeightField {
 public:
  float eval(const vec2&, const vec2&, const vec2&) const override { return 0.0f; }
  float featureSize() const override { return 1.0f / 256.0f; }
  bool range(float* lo, float* hi) const override {
    *lo = -0.01f;
    *hi = 0.01f;
    return true;
  }
  const char* describe() const override { return "flat"; }
};

class Black final : public Material {
 public:
  const Bsdf* bsdf(const ShadingPoint&, Arena&) const override { return nullptr; }
};

// Params backed by a JSON object that records every key the plugin asks about. Values come
// from the object when present (with the host's type checks), defaults otherwise; textures,
// height fields and nested materials are stand-ins and always present, so a wrapper's
// required keys never stop create() before it has read the rest.
class RecordingParams final : public Params {
 public:
  explicit RecordingParams(json object = json::object()) : object_(std::move(object)) {}

  bool has(const char* key) const override {
    read_.insert(key);
    return object_.contains(key);
  }
  float getFloat(const char* key, float def) const override {
    const json* v = find(key);
    if (!v) return def;
    if (!v->is_number()) fail(std::string("'") + key + "' must be a number");
    return v->get<float>();
  }
  int getInt(const char* key, int def) const override {
    const json* v = find(key);
    if (!v) return def;
    if (!v->is_number_integer()) fail(std::string("'") + key + "' must be an integer");
    return v->get<int>();
  }
  bool getBool(const char* key, bool def) const override {
    const json* v = find(key);
    if (!v) return def;
    if (!v->is_boolean()) fail(std::string("'") + key + "' must be true or false");
    return v->get<bool>();
  }
  Color getColor(const char* key, const Color& def) const override {
    const json* v = find(key);
    if (!v) return def;
    if (v->is_number()) return Color(v->get<float>());
    if (v->is_array() && v->size() == 3)
      return Color((*v)[0].get<float>(), (*v)[1].get<float>(), (*v)[2].get<float>());
    fail(std::string("'") + key + "' must be a number or [r, g, b]");
  }
  std::string getString(const char* key, const std::string& def) const override {
    const json* v = find(key);
    if (!v) return def;
    if (!v->is_string()) fail(std::string("'") + key + "' must be a string");
    return v->get<std::string>();
  }
  const Texture* getTexture(const char* key, const Color& def) const override {
    const json* v = find(key);
    if (v && v->is_object() && !v->contains("texture"))
      fail(std::string("'") + key + "' must be a colour or {\"texture\": ...}");
    textures_.push_back(
        std::make_unique<ConstantTexture>(v && !v->is_object() ? getColor(key, def) : def));
    return textures_.back().get();
  }
  const Texture* getDataTexture(const char* key, const Color& def) const override {
    return getTexture(key, def);
  }
  const HeightField* getHeight(const char* key) const override {
    find(key);
    return &height_;
  }
  const Material* getMaterial(const char* key) const override {
    find(key);
    return &material_;
  }
  [[noreturn]] void fail(const std::string& message) const override { throw InputError(message); }
  void warn(const std::string& message) const override { warnings_.push_back(message); }

  const std::set<std::string>& read() const { return read_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  const json* find(const char* key) const {
    read_.insert(key);
    auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }

  json object_;
  mutable std::set<std::string> read_;
  mutable std::vector<std::string> warnings_;
  mutable std::vector<std::unique_ptr<Texture>> textures_;
  FlatHeight height_;
  Black material_;
};

// Runs the plugin's create() (and destroy()) on `params`.
void create(const PluginInfo& info, const RecordingParams& params) {
  Material* m = info.create(params);
  ASSERT_NE(m, nullptr) << info.name;
  info.destroy(m);
}

std::set<std::string> tableNames(const PluginInfo& info) {
  const auto names = parameterNames(info);
  return std::set<std::string>(names.begin(), names.end());
}

std::string join(const std::set<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out.empty() ? "(none)" : out;
}

// Keys read but not in the table, and table rows never read, over all the runs in `reads`.
struct Drift {
  std::set<std::string> undocumented, unread;
  bool none() const { return undocumented.empty() && unread.empty(); }
};
Drift drift(const std::set<std::string>& table, const std::vector<std::set<std::string>>& reads) {
  Drift d;
  std::set<std::string> all;
  for (const auto& r : reads) {
    all.insert(r.begin(), r.end());
    for (const auto& key : r)
      if (!table.count(key)) d.undocumented.insert(key);
  }
  for (const auto& key : table)
    if (!all.count(key)) d.unread.insert(key);
  return d;
}

// The scene example's materials of type `name` (the example is a {"materials": {...}} snippet).
std::vector<json> exampleMaterials(const PluginInfo& info, const std::string& type) {
  std::vector<json> out;
  const json example = json::parse(info.example);
  for (const auto& item : example.at("materials").items())
    if (item.value().value("type", "") == type) out.push_back(item.value());
  return out;
}

TEST(ParamTable, EveryShippedPluginIsBuiltAndExportsItsDoc) {
  const auto built = builtPlugins();
  for (const auto& name : kShippedPlugins) {
    EXPECT_TRUE(std::count(built.begin(), built.end(), name)) << name << ".so not built";
    const PluginInfo& info = loadBuiltPlugin(name);
    EXPECT_EQ(std::string(info.name), name);
    ASSERT_GT(info.paramGroupCount, 0u) << name;
    EXPECT_STREQ(info.paramGroups[0].title, "") << name << ": its own parameters come first";
    EXPECT_GT(info.paramGroups[0].count, 0u) << name;
    ASSERT_NE(info.example, nullptr) << name;
  }
}

TEST(ParamTable, RowsAreCompleteAndNamesUnique) {
  for (const auto& name : builtPlugins()) {
    const PluginInfo& info = loadBuiltPlugin(name);
    const auto names = parameterNames(info);
    EXPECT_EQ(tableNames(info).size(), names.size()) << name << ": a key is listed twice";
    for (size_t g = 0; g < info.paramGroupCount; ++g) {
      const ParamGroup& group = info.paramGroups[g];
      ASSERT_NE(group.title, nullptr) << name;
      for (size_t i = 0; i < group.count; ++i) {
        const ParamDoc& p = group.params[i];
        for (const char* field : {p.name, p.type, p.def, p.meaning}) {
          ASSERT_NE(field, nullptr) << name << " row " << i;
          EXPECT_NE(std::string(field), "") << name << " row " << (p.name ? p.name : "?");
        }
      }
    }
  }
}

TEST(ParamTable, NamesExactlyTheKeysCreateReads) {
  for (const auto& name : builtPlugins()) {
    const PluginInfo& info = loadBuiltPlugin(name);
    std::vector<std::set<std::string>> reads;
    RecordingParams defaults;
    create(info, defaults);
    reads.push_back(defaults.read());
    for (const json& spec : exampleMaterials(info, name)) {
      RecordingParams params(spec);
      create(info, params);
      reads.push_back(params.read());
    }
    const Drift d = drift(tableNames(info), reads);
    EXPECT_TRUE(d.none()) << name << ": read but not in the table: " << join(d.undocumented)
                          << "; in the table but never read: " << join(d.unread);
  }
}

TEST(ParamTable, ExampleUsesDocumentedKeysAndCreatesCleanly) {
  for (const auto& name : builtPlugins()) {
    const PluginInfo& info = loadBuiltPlugin(name);
    json example;
    ASSERT_NO_THROW(example = json::parse(info.example)) << name << ":\n" << info.example;
    ASSERT_TRUE(example.contains("materials") && example["materials"].is_object()) << name;
    EXPECT_FALSE(exampleMaterials(info, name).empty()) << name << ": the example never uses it";
    // Every material of the snippet, for its own plugin (a wrapper's base included).
    for (const auto& material : example["materials"].items()) {
      const std::string& key = material.key();
      const json& spec = material.value();
      ASSERT_TRUE(spec.contains("type")) << name << ": materials[" << key << "]";
      const PluginInfo& plugin = loadBuiltPlugin(spec["type"].get<std::string>());
      const auto table = tableNames(plugin);
      for (const auto& item : spec.items())
        EXPECT_TRUE(item.key() == "type" || table.count(item.key()))
            << name << ": materials[" << key << "] uses '" << item.key()
            << "', which the table of '" << plugin.name << "' does not list";
      RecordingParams params(spec);
      EXPECT_NO_THROW(create(plugin, params)) << name << ": materials[" << key << "]";
      EXPECT_TRUE(params.warnings().empty())
          << name << ": materials[" << key << "] warns: " << params.warnings().front();
    }
  }
}

// The check above can fail: a plugin whose table lists "a", "c" and whose create() reads "a",
// "b" is caught both ways.
TEST(ParamTable, DriftIsCaughtBothWays) {
  static const ParamDoc rows[] = {{"a", "float", "0", "documented and read"},
                                  {"c", "float", "0", "documented, never read"}};
  static const ParamGroup groups[] = {paramGroup("", rows)};
  static const PluginInfo info{kPluginApiVersion,
                               "drifting",
                               "a plugin whose table and reads disagree",
                               [](const Params& p) -> Material* {
                                 p.getFloat("a", 0);
                                 p.has("b");
                                 return new Black;
                               },
                               [](Material* m) { delete m; },
                               groups,
                               1,
                               "{}"};
  RecordingParams params;
  create(info, params);
  const Drift d = drift(tableNames(info), {params.read()});
  EXPECT_EQ(d.undocumented, std::set<std::string>{"b"});
  EXPECT_EQ(d.unread, std::set<std::string>{"c"});
}

}  // namespace
}  // namespace relief::test

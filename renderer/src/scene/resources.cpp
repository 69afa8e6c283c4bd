#include "scene/resources.h"

#include <filesystem>

#include "core/error.h"
#include "core/json_checks.h"
#include "textures/textures.h"

namespace relief {

using nlohmann::json;

namespace {

// Passes unchanged through every level of the chain it cut (no prefix per level).
class NestingError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace

SceneResources::SceneResources(std::string baseDir) : baseDir_(std::move(baseDir)) {}
SceneResources::~SceneResources() {
  // Materials may hold pointers to textures and to each other: destroy them first, the
  // most recently created (outermost wrappers) first.
  while (!materials_.empty()) materials_.pop_back();
}

std::vector<std::string> SceneResources::inputFiles() const {
  std::lock_guard<std::mutex> lock(inputMutex_);
  return inputFiles_;
}

std::string SceneResources::resolvePath(const std::string& file) const {
  const std::string resolved = resolveName(file);
  std::lock_guard<std::mutex> lock(inputMutex_);
  inputFiles_.push_back(resolved);
  return resolved;
}

std::string SceneResources::resolveName(const std::string& file) const {
  std::filesystem::path p(file);
  if (p.is_absolute()) return p.string();
  const std::filesystem::path own = baseDir_.empty() ? p : std::filesystem::path(baseDir_) / p;
  std::error_code ec;
  if (std::filesystem::exists(own, ec)) return own.string();
  for (const auto& dir : searchPaths_) {
    const std::filesystem::path candidate = std::filesystem::path(dir) / p;
    if (std::filesystem::exists(candidate, ec)) return candidate.string();
  }
  return own.string();  // missing: the error names the scene-relative path
}

void SceneResources::declareMaterial(const std::string& name, const json& spec,
                                     const std::string& where) {
  named_[name] = Named{spec, where, nullptr, false};
}

const Material* SceneResources::namedMaterial(const std::string& name, const std::string& where) {
  auto it = named_.find(name);
  if (it == named_.end()) throw InputError(where + ": no material named '" + name + "'");
  Named& n = it->second;
  if (n.created) return n.created;
  if (n.creating) throw InputError(n.where + ": material '" + name + "' contains itself");
  n.creating = true;
  n.created = material(n.spec, n.where);
  n.creating = false;
  return n.created;
}

const Texture* SceneResources::constantTexture(const Color& value) {
  return adopt(makeConstantTexture(value));
}

const Texture* SceneResources::texture(const json& spec, bool srgb, const std::string& where) {
  if (!spec.contains("texture") || !spec["texture"].is_string())
    throw InputError(where + ": a texture needs {\"texture\": \"file\"}, got " + quoteJson(spec));
  TextureFileRecorder recording(&textureFiles_);
  return adopt(
      makeImageTexture(spec, srgb, resolvePath(spec["texture"].get<std::string>()), where));
}

const HeightField* SceneResources::height(const json& spec, const std::string& where) {
  // The relief's "scale" travels inside the spec; the field applies it to every lookup.
  json field = spec;
  float scale = 1.0f;
  if (field.is_object() && field.contains("scale")) {
    if (!field["scale"].is_number() || !std::isfinite(field["scale"].get<float>()))
      throw InputError(where + ": 'scale' must be a finite number");
    scale = field["scale"].get<float>();
    field.erase("scale");
  }
  // An image field's file goes through the search path like every other file name; made
  // absolute, since the field joins a relative name to baseDir once more.
  if (field.is_object() && field.contains("file") && field["file"].is_string())
    field["file"] =
        std::filesystem::absolute(resolvePath(field["file"].get<std::string>())).string();
  TextureFileRecorder recording(&textureFiles_);
  return adopt(makeHeightField(field, scale, baseDir_, where));
}

const Material* SceneResources::material(const json& spec, const std::string& where) {
  if (spec.is_string()) return namedMaterial(spec.get<std::string>(), where);
  // Each wrapper level (bump around a base, mix of two, ...) recurses through the plugin: a
  // limit, so a chain 20,000 deep is an error instead of a stack overflow.
  if (nesting_ >= kMaxMaterialNesting)
    throw NestingError(where + ": materials nested more than " +
                       std::to_string(kMaxMaterialNesting) +
                       " levels deep (wrappers such as bump, normalmap or mix around a base)");
  struct Level {
    int& depth;
    explicit Level(int& d) : depth(++d) {}
    ~Level() { --depth; }
  } level(nesting_);
  if (!spec.is_object() || !spec.contains("type") || !spec["type"].is_string())
    throw InputError(where + ": a material needs a \"type\" naming its plugin, got " +
                     quoteJson(spec));
  const std::string type = spec["type"].get<std::string>();
  JsonParams params(spec, where, *this);
  MaterialPtr m;
  try {
    m = PluginRegistry::instance().create(type, params);
  } catch (const NestingError&) {
    throw;
  } catch (const InputError& e) {
    // Registry errors do not know the scene; plugin errors (via params.fail) already do.
    const std::string what = e.what();
    if (what.rfind(where, 0) == 0) throw;
    throw InputError(where + ": " + what);
  }
  if (!m) throw InputError(where + ": plugin '" + type + "' returned no material");
  for (const auto& key : params.unusedKeys()) {
    const std::string nearest = nearestKey(key, params.usedKeys());
    warnOnce(where + ": plugin '" + type + "' ignores the key '" +
             (key.size() > 80 ? key.substr(0, 80) + "…" : key) + "'" +
             (nearest.empty() ? "" : " (did you mean '" + nearest + "'?)"));
  }
  return adopt(std::move(m));
}

const Material* SceneResources::adopt(MaterialPtr material) {
  materials_.push_back(std::move(material));
  return materials_.back().get();
}
const Texture* SceneResources::adopt(std::unique_ptr<Texture> texture) {
  textures_.push_back(std::move(texture));
  return textures_.back().get();
}
const HeightField* SceneResources::adopt(std::unique_ptr<HeightField> height) {
  heights_.push_back(std::move(height));
  return heights_.back().get();
}

}  // namespace relief

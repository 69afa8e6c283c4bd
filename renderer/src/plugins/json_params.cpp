#include "plugins/json_params.h"

#include "core/error.h"
#include "core/json_checks.h"

namespace relief {

using nlohmann::json;

Color parseColor(const json& v, const std::string& where) {
  if (v.is_number()) {
    const float x = v.get<float>();
    if (!std::isfinite(x)) throw InputError(where + ": colour is not finite");
    return Color(x);
  }
  if (v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number()) {
    Color c(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
    if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z))
      throw InputError(where + ": colour is not finite");
    return c;
  }
  throw InputError(where + ": expected a number or [r, g, b], got " + quoteJson(v));
}

JsonParams::JsonParams(const json& object, std::string where, ParamContext& context)
    : object_(object), where_(std::move(where)), context_(context) {}

const json* JsonParams::lookup(const char* key) const {
  used_.insert(key);
  if (!object_.is_object()) return nullptr;
  auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

bool JsonParams::has(const char* key) const {
  return object_.is_object() && object_.contains(key);
}

float JsonParams::getFloat(const char* key, float def) const {
  const json* v = lookup(key);
  if (!v) return def;
  if (!v->is_number()) fail(std::string("'") + key + "' must be a number, got " + quoteJson(*v));
  const float x = v->get<float>();
  if (!std::isfinite(x)) fail(std::string("'") + key + "' is not finite");
  return x;
}

int JsonParams::getInt(const char* key, int def) const {
  const json* v = lookup(key);
  if (!v) return def;
  if (!v->is_number_integer())
    fail(std::string("'") + key + "' must be an integer, got " + quoteJson(*v));
  // In 64 bits first: get<int> would wrap 4294967298 to 2.
  return int(checkedInteger(*v, INT32_MIN, INT32_MAX, where_ + ": '" + key + "'"));
}

bool JsonParams::getBool(const char* key, bool def) const {
  const json* v = lookup(key);
  if (!v) return def;
  if (!v->is_boolean())
    fail(std::string("'") + key + "' must be true or false, got " + quoteJson(*v));
  return v->get<bool>();
}

Color JsonParams::getColor(const char* key, const Color& def) const {
  const json* v = lookup(key);
  if (!v) return def;
  return parseColor(*v, where_ + ": '" + key + "'");
}

std::string JsonParams::getString(const char* key, const std::string& def) const {
  const json* v = lookup(key);
  if (!v) return def;
  if (!v->is_string()) fail(std::string("'") + key + "' must be a string, got " + quoteJson(*v));
  return v->get<std::string>();
}

const Texture* JsonParams::textureImpl(const char* key, const Color& def, bool srgb) const {
  const json* v = lookup(key);
  if (!v) return context_.constantTexture(def);
  if (v->is_object()) return context_.texture(*v, srgb, where_ + ": '" + key + "'");
  return context_.constantTexture(parseColor(*v, where_ + ": '" + key + "'"));
}

const Texture* JsonParams::getTexture(const char* key, const Color& def) const {
  return textureImpl(key, def, true);
}

const Texture* JsonParams::getDataTexture(const char* key, const Color& def) const {
  return textureImpl(key, def, false);
}

const HeightField* JsonParams::getHeight(const char* key) const {
  const json* v = lookup(key);
  if (!v) return nullptr;
  return context_.height(*v, where_ + ": '" + key + "'");
}

const Material* JsonParams::getMaterial(const char* key) const {
  const json* v = lookup(key);
  if (!v) return nullptr;
  return context_.material(*v, where_ + ": '" + key + "'");
}

void JsonParams::fail(const std::string& message) const {
  throw InputError(where_ + ": " + message);
}

void JsonParams::warn(const std::string& message) const {
  warnOnce(where_ + ": " + message);
}

std::vector<std::string> JsonParams::usedKeys() const {
  return std::vector<std::string>(used_.begin(), used_.end());
}

std::vector<std::string> JsonParams::unusedKeys() const {
  std::vector<std::string> out;
  if (!object_.is_object()) return out;
  for (auto it = object_.begin(); it != object_.end(); ++it)
    if (it.key() != "type" && it.key() != "relief" && !used_.count(it.key()))
      out.push_back(it.key());
  return out;
}

}  // namespace relief

// glTF import through tinygltf (see gltf_loader.h for the mapping). tinygltf parses the
// file and resolves buffers; everything it does not check (accessor ranges, strides, index
// and attribute types, node cycles) is checked here, so that a broken file is an
// InputError naming it rather than an out-of-bounds read. Images are never decoded here:
// OpenImageIO reads them later by path, so embedded ones are spilled to a cache folder.
#include "scene/gltf_loader.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <map>
#include <optional>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_checks.h"
#include "textures/textures.h"

namespace relief {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using uchar = unsigned char;

// tinygltf's image callback: keep the encoded bytes (PNG, JPEG, ...) instead of decoding
// them, and nothing at all for external files, which are referenced by path.
bool keepEncodedImage(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (!image->uri.empty()) return true;
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

std::string urlDecode(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uchar(uri[i + 1])) &&
        std::isxdigit(uchar(uri[i + 2]))) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

std::string extensionFor(const std::string& mimeType, const std::vector<unsigned char>& bytes) {
  static const std::map<std::string, std::string> byMime = {
      {"image/png", "png"},   {"image/jpeg", "jpg"},        {"image/bmp", "bmp"},
      {"image/gif", "gif"},   {"image/webp", "webp"},       {"image/ktx2", "ktx2"},
      {"image/x-exr", "exr"}, {"image/vnd.radiance", "hdr"}};
  if (auto it = byMime.find(mimeType); it != byMime.end()) return it->second;
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), "\x89PNG", 4) == 0) return "png";
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return "jpg";
  return "bin";
}

// The embedded-image cache: <relief cache>/gltf-images/<hash of the bytes>.<ext>. Named by
// content, so the same image embedded twice (in one file or several) is one file, and so one
// TextureSystem handle and one MIP pyramid; bounded by age and size (pruneImageCache).
constexpr auto kImageCacheMaxAge = std::chrono::hours(24 * 30);
constexpr uintmax_t kImageCacheMaxBytes = uintmax_t(512) << 20;
// Younger entries are never pruned for size: another relief may be about to read them.
constexpr auto kImageCacheMinAge = std::chrono::hours(1);

bool fileHoldsBytes(const fs::path& file, const std::vector<unsigned char>& bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec) || fs::file_size(file, ec) != bytes.size()) return false;
  std::ifstream in(file, std::ios::binary);
  std::vector<unsigned char> stored(bytes.size());
  return in.read(reinterpret_cast<char*>(stored.data()), std::streamsize(stored.size())) &&
         stored == bytes;
}

// Removes entries older than kImageCacheMaxAge, then the oldest until the folder holds at most
// kImageCacheMaxBytes (sparing those younger than kImageCacheMinAge).
void pruneImageCache(const fs::path& dir) {
  struct Entry {
    fs::path file;
    fs::file_time_type time;
    uintmax_t bytes;
  };
  std::vector<Entry> entries;
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& item : fs::directory_iterator(dir, ec)) {
    if (!item.is_regular_file(ec)) continue;
    const auto time = item.last_write_time(ec);
    if (ec) continue;
    if (now - time > kImageCacheMaxAge) {
      fs::remove(item.path(), ec);
      continue;
    }
    entries.push_back({item.path(), time, item.file_size(ec)});
  }
  uintmax_t total = 0;
  for (const Entry& e : entries) total += e.bytes;
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.time < b.time; });
  for (const Entry& e : entries) {
    if (total <= kImageCacheMaxBytes || now - e.time < kImageCacheMinAge) break;
    if (fs::remove(e.file, ec)) total -= e.bytes;
  }
}

// The cache file holding `bytes`, written (atomically: a concurrent render sees it whole or
// not at all) when it is missing or differs.
fs::path cachedEmbeddedImage(const std::vector<unsigned char>& bytes, const std::string& ext) {
  const fs::path dir = reliefCacheDir("gltf-images");
  const std::string_view view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const fs::path file = dir / (hexHash(std::string(view)) + "." + ext);
  // An entry in use is renewed at half its age limit, so pruning never takes it mid-render.
  // (Renewing changes its version key: its linear sRGB copy is remade then, once.)
  std::error_code ec;
  const auto age = fs::file_time_type::clock::now() - fs::last_write_time(file, ec);
  if (!ec && age < kImageCacheMaxAge / 2 && fileHoldsBytes(file, bytes)) return file;
  writeFileAtomically(file.string(), view);
  pruneImageCache(dir);
  return file;
}

// How tinygltf decodes a URI before it asks for the file ('+' is a space, as in a query).
std::string tinygltfDecode(const std::string& uri) {
  std::string out;
  auto hex = [](char c) -> int {
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : 0;
  };
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += char((hex(uri[i + 1]) << 4) | hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// "http:", "file:", "C:" ...: RFC 3986's scheme, letters first.
bool hasScheme(const std::string& uri) {
  if (uri.empty() || !std::isalpha(uchar(uri[0]))) return false;
  for (size_t i = 1; i < uri.size(); ++i) {
    if (uri[i] == ':') return true;
    if (!std::isalnum(uchar(uri[i])) && uri[i] != '+' && uri[i] != '-' && uri[i] != '.')
      return false;
  }
  return false;
}

bool isInside(const fs::path& file, const fs::path& dir) {
  auto [d, f] = std::mismatch(dir.begin(), dir.end(), file.begin(), file.end());
  return d == dir.end();
}

// What a glTF may read: files inside its own folder or a --search-path folder, judged after
// ".." and symlinks are resolved, plus data: URIs. Every buffer and image URI is checked up
// front (an InputError naming the URI), and tinygltf reads only through the callbacks below,
// which serve exactly the files the check resolved.
class UriSandbox {
 public:
  UriSandbox(std::string gltfPath, const std::vector<std::string>& searchPaths)
      : gltfPath_(std::move(gltfPath)) {
    const std::string own = fs::path(gltfPath_).parent_path().string();
    roots_.push_back(own.empty() ? fs::path(".") : fs::path(own));
    for (const auto& dir : searchPaths) roots_.emplace_back(dir);
    std::error_code ec;
    for (const auto& root : roots_) {
      const fs::path canonical = fs::weakly_canonical(fs::absolute(root, ec), ec);
      canonicalRoots_.push_back(ec ? root.lexically_normal() : canonical);
    }
    // tinygltf joins its base folder (the text before the last '/') and the decoded URI.
    const size_t slash = gltfPath_.find_last_of('/');
    tinygltfBase_ = slash == std::string::npos ? "" : gltfPath_.substr(0, slash);
  }

  // `what` is e.g. "buffer 0"; throws InputError (via fail) for a URI the glTF may not read.
  template <class Fail>
  void check(const std::string& what, const std::string& uri, const Fail& fail) {
    if (uri.size() >= 5 && std::equal(uri.begin(), uri.begin() + 5, "data:", [](char a, char b) {
          return std::tolower(uchar(a)) == b;
        }))
      return;  // embedded bytes
    const std::string shown = "URI '" + (uri.size() > 80 ? uri.substr(0, 80) + "…" : uri) + "'";
    const std::string rule =
        " (a glTF may read only files in its own folder and the --search-path folders)";
    if (hasScheme(uri))
      fail(what + " " + shown + ": only relative file names and data: URIs are allowed" + rule);
    for (const std::string& decoded : {urlDecode(uri), tinygltfDecode(uri)}) {
      if (resolved_.count(decoded)) continue;
      if (decoded.empty()) continue;  // tinygltf reports it
      if (decoded[0] == '/') fail(what + " " + shown + " is an absolute path" + rule);
      if (hasScheme(decoded))
        fail(what + " " + shown + ": only relative file names and data: URIs are allowed" + rule);
      std::optional<fs::path> found;
      for (size_t r = 0; r < roots_.size() && !found; ++r) {
        std::error_code ec;
        const fs::path candidate = roots_[r] / decoded;
        const bool exists = fs::exists(candidate, ec);
        const fs::path canonical = exists ? fs::canonical(candidate, ec)
                                          : fs::weakly_canonical(fs::absolute(candidate), ec);
        if (ec || !allowed(canonical))
          fail(what + " " + shown + " points outside the glTF's folder" + rule);
        if (exists) found = canonical;
      }
      // Missing everywhere: tinygltf (buffers) or the texture reader (images) names it.
      resolved_[decoded] = found ? *found : roots_[0] / decoded;
    }
  }

  // The file relief reads for a URI as written in the glTF (after the check).
  std::string fileFor(const std::string& uri) const {
    auto it = resolved_.find(urlDecode(uri));
    return it == resolved_.end() ? std::string() : it->second.string();
  }

  tinygltf::FsCallbacks callbacks() {
    tinygltf::FsCallbacks fs{};
    fs.FileExists = [](const std::string& path, void* self) {
      std::error_code ec;
      const std::string file = static_cast<UriSandbox*>(self)->fileAsked(path);
      return !file.empty() && fs::is_regular_file(file, ec);
    };
    // No ~ or $VAR expansion (tinygltf's default runs wordexp on file names).
    fs.ExpandFilePath = [](const std::string& path, void*) { return path; };
    fs.ReadWholeFile = [](std::vector<unsigned char>* out, std::string* err,
                          const std::string& path, void* self) {
      const std::string file = static_cast<UriSandbox*>(self)->fileAsked(path);
      if (file.empty()) {
        if (err) *err += "relief does not read " + path + " for a glTF\n";
        return false;
      }
      std::ifstream in(file, std::ios::binary);
      if (!in) {
        if (err) *err += "cannot open " + file + "\n";
        return false;
      }
      out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      return true;
    };
    fs.WriteWholeFile = [](std::string* err, const std::string&, const std::vector<uchar>&, void*) {
      if (err) *err += "relief never writes through tinygltf\n";
      return false;
    };
    fs.user_data = this;
    return fs;
  }

 private:
  bool allowed(const fs::path& canonical) const {
    for (const auto& root : canonicalRoots_)
      if (isInside(canonical, root)) return true;
    return false;
  }

  // The file behind a path tinygltf asks for: the glTF itself, or a checked URI joined to
  // its base folder (never the "./<uri>" it tries next); empty when not allowed. Checked
  // again at read time, in case a symlink changed since.
  std::string fileAsked(const std::string& path) const {
    if (path == gltfPath_) return path;
    std::string key;
    if (tinygltfBase_.empty())
      key = path;
    else if (path.rfind(tinygltfBase_ + "/", 0) == 0)
      key = path.substr(tinygltfBase_.size() + 1);
    else
      return "";
    auto it = resolved_.find(key);
    if (it == resolved_.end()) return "";
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(it->second, ec);
    return !ec && allowed(canonical) ? canonical.string() : "";
  }

  std::string gltfPath_, tinygltfBase_;
  std::vector<fs::path> roots_, canonicalRoots_;
  std::map<std::string, fs::path> resolved_;  // decoded URI → file
};

int componentSize(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

int componentCount(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return 0;  // matrices never occur in the attributes we read
  }
}

// One component, converted as the glTF spec says for normalized integers.
double decodeComponent(const unsigned char* p, int componentType, bool normalized) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = int8_t(p[0]);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default:
      return 0;
  }
}

class GltfImporter {
 public:
  GltfImporter(std::string path, const std::vector<std::string>& searchPaths)
      : path_(std::move(path)), sandbox_(path_, searchPaths) {}

  GltfContent run() {
    parse();
    for (const std::string& name : model_.extensionsRequired) {
      static const std::set<std::string> supported = {
          "KHR_mesh_quantization", "KHR_materials_emissive_strength", "KHR_materials_ior",
          "KHR_materials_specular", "KHR_texture_transform"};
      if (!supported.count(name)) fail("requires the unsupported glTF extension " + name);
    }
    for (size_t i = 0; i < model_.materials.size(); ++i) {
      content_.materials.push_back(materialSpec(model_.materials[i], int(i)));
      content_.materialNames.push_back(model_.materials[i].name);
    }
    for (size_t i = 0; i < model_.materials.size(); ++i)
      materialAlpha_.push_back(alphaOf(model_.materials[i], int(i)));
    primitiveMesh_.resize(model_.meshes.size());
    for (size_t m = 0; m < model_.meshes.size(); ++m) {
      primitiveMesh_[m].assign(model_.meshes[m].primitives.size(), kNotLoaded);
    }
    for (int root : sceneRoots()) visitNode(root, glm::mat4(1), 0);
    if (content_.instances.empty()) warn("the scene has no triangle meshes");
    if (!model_.animations.empty()) warn("animations are ignored");
    return std::move(content_);
  }

 private:
  static constexpr int64_t kNotLoaded = -2, kSkipped = -1;

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(path_ + ": " + problem);
  }
  void warn(const std::string& message) const { warnOnce(path_ + ": " + message); }

  void parse() {
    std::error_code ec;
    if (!fs::is_regular_file(path_, ec)) fail("no such file");
    char magic[4] = {};
    {
      std::ifstream in(path_, std::ios::binary);
      if (!in) fail("cannot be opened");
      in.read(magic, 4);
    }
    const bool binary = std::memcmp(magic, "glTF", 4) == 0;
    checkUris(binary);
    tinygltf::TinyGLTF reader;
    reader.SetImageLoader(keepEncodedImage, nullptr);
    reader.SetFsCallbacks(sandbox_.callbacks());
    std::string error, warning;
    bool ok = false;
    try {
      ok = binary ? reader.LoadBinaryFromFile(&model_, &error, &warning, path_)
                  : reader.LoadASCIIFromFile(&model_, &error, &warning, path_);
    } catch (const std::exception& e) {
      ok = false;
      error += e.what();
    }
    const auto trim = [](std::string s) {
      while (!s.empty() && std::isspace(uchar(s.back()))) s.pop_back();
      return s;
    };
    if (!warning.empty()) warn(trim(warning));
    if (!ok) {
      error = trim(error);
      fail(std::string("not a valid ") + (binary ? "glTF binary" : "glTF file") +
           (error.empty() ? "" : ": " + error));
    }
  }

  // The glTF's JSON (the whole .gltf, or a .glb's JSON chunk), depth-checked before tinygltf
  // recurses into it, then every buffer and image URI through the sandbox.
  void checkUris(bool binary) {
    std::ifstream in(path_, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (binary) {
      // 12-byte header, then the first chunk: length, type "JSON", bytes.
      uint32_t length = 0;
      if (text.size() < 20 || std::memcmp(text.data() + 16, "JSON", 4) != 0) return;
      std::memcpy(&length, text.data() + 12, 4);
      if (length > text.size() - 20) return;  // tinygltf reports the broken binary
      text = text.substr(20, length);
    }
    checkJsonDepth(text, path_);
    const json root = json::parse(text, nullptr, false);
    if (!root.is_object()) return;  // tinygltf reports the syntax error
    for (const char* kind : {"buffers", "images"}) {
      const json& list = root.value(kind, json::array());
      if (!list.is_array()) continue;
      for (size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_object() || !list[i].contains("uri") || !list[i]["uri"].is_string())
          continue;
        const std::string what = std::string(kind) == "buffers" ? "buffer " + std::to_string(i)
                                                                : "image " + std::to_string(i);
        sandbox_.check(what, list[i]["uri"].get<std::string>(),
                       [this](const std::string& problem) { fail(problem); });
      }
    }
  }

  std::vector<int> sceneRoots() const {
    if (!model_.scenes.empty()) {
      const int scene =
          model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size()
              ? model_.defaultScene
              : 0;
      return model_.scenes[size_t(scene)].nodes;
    }
    // No scene: every node nobody lists as a child is a root.
    std::vector<bool> isChild(model_.nodes.size(), false);
    for (const tinygltf::Node& node : model_.nodes) {
      for (int child : node.children) {
        if (child >= 0 && size_t(child) < isChild.size()) isChild[size_t(child)] = true;
      }
    }
    std::vector<int> roots;
    for (size_t i = 0; i < model_.nodes.size(); ++i) {
      if (!isChild[i]) roots.push_back(int(i));
    }
    return roots;
  }

  glm::mat4 localTransform(const tinygltf::Node& node, int index) const {
    glm::mat4 local(1);
    if (node.matrix.size() == 16) {
      for (int i = 0; i < 16; ++i) glm::value_ptr(local)[i] = float(node.matrix[size_t(i)]);
    } else {
      if (node.translation.size() == 3) {
        local = glm::translate(
            local, glm::vec3(node.translation[0], node.translation[1], node.translation[2]));
      }
      if (node.rotation.size() == 4) {  // glTF stores x, y, z, w; glm::quat takes w first
        const glm::quat q(float(node.rotation[3]), float(node.rotation[0]), float(node.rotation[1]),
                          float(node.rotation[2]));
        local = local * glm::mat4_cast(glm::normalize(q));
      }
      if (node.scale.size() == 3) {
        local = glm::scale(local, glm::vec3(node.scale[0], node.scale[1], node.scale[2]));
      }
    }
    for (int i = 0; i < 16; ++i) {
      if (!std::isfinite(glm::value_ptr(local)[i])) {
        fail("node " + std::to_string(index) + " has a non-finite transform");
      }
    }
    return local;
  }

  void visitNode(int index, const glm::mat4& parent, size_t depth) {
    if (index < 0 || size_t(index) >= model_.nodes.size()) {
      fail("refers to node " + std::to_string(index) + ", which does not exist");
    }
    if (depth > model_.nodes.size()) fail("the node hierarchy contains a cycle");
    const tinygltf::Node& node = model_.nodes[size_t(index)];
    const glm::mat4 world = parent * localTransform(node, index);
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= model_.meshes.size()) {
        fail("node " + std::to_string(index) + " refers to mesh " + std::to_string(node.mesh) +
             ", which does not exist");
      }
      if (node.skin >= 0) warn("skins are ignored (meshes are drawn in their bind pose)");
      const size_t primitives = model_.meshes[size_t(node.mesh)].primitives.size();
      for (size_t p = 0; p < primitives; ++p) {
        const int64_t mesh = primitiveMesh(size_t(node.mesh), p);
        if (mesh >= 0) content_.instances.push_back({uint32_t(mesh), world});
      }
    }
    if (node.camera >= 0 && !content_.camera) {
      if (size_t(node.camera) >= model_.cameras.size()) {
        fail("node " + std::to_string(index) + " refers to camera " + std::to_string(node.camera) +
             ", which does not exist");
      }
      const tinygltf::Camera& camera = model_.cameras[size_t(node.camera)];
      if (camera.type == "perspective") {
        GltfCamera result;
        result.toWorld = world;
        result.yfov = float(camera.perspective.yfov);
        result.aspect = float(camera.perspective.aspectRatio);
        result.znear = float(camera.perspective.znear);
        result.name = camera.name;
        if (!(result.yfov > 0 && result.yfov < float(M_PI))) {
          fail("camera " + std::to_string(node.camera) + " has an invalid yfov");
        }
        content_.camera = result;
      } else {
        warn("orthographic cameras are ignored");
      }
    }
    for (int child : node.children) visitNode(child, world, depth + 1);
  }

  // ---- Accessors -----------------------------------------------------------------------

  // Start and stride of `count` elements of `elementSize` bytes at `byteOffset` in a buffer
  // view, after checking they lie inside the view and the view inside its buffer.
  std::pair<const unsigned char*, size_t> locate(int viewIndex, size_t byteOffset, size_t count,
                                                 size_t elementSize, bool useViewStride,
                                                 const std::string& what) const {
    if (viewIndex < 0 || size_t(viewIndex) >= model_.bufferViews.size()) {
      fail(what + " refers to bufferView " + std::to_string(viewIndex) + ", which does not exist");
    }
    const tinygltf::BufferView& view = model_.bufferViews[size_t(viewIndex)];
    if (view.buffer < 0 || size_t(view.buffer) >= model_.buffers.size()) {
      fail("bufferView " + std::to_string(viewIndex) + " refers to a buffer that does not exist");
    }
    const std::vector<unsigned char>& data = model_.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) {
      fail("bufferView " + std::to_string(viewIndex) + " lies outside its buffer");
    }
    const size_t stride = useViewStride && view.byteStride ? view.byteStride : elementSize;
    if (stride < elementSize) {
      fail("bufferView " + std::to_string(viewIndex) + " has a byteStride smaller than " + what +
           "'s elements");
    }
    if (count > 0) {
      const bool fits = byteOffset <= view.byteLength &&
                        elementSize <= view.byteLength - byteOffset &&
                        count - 1 <= (view.byteLength - byteOffset - elementSize) / stride;
      if (!fits) fail(what + " reads past the end of bufferView " + std::to_string(viewIndex));
    }
    return {data.data() + view.byteOffset + byteOffset, stride};
  }

  // The accessor's elements as `components` values of type T each, sparse substitution
  // applied; components must match the accessor's type exactly.
  template <class T>
  std::vector<T> readAccessor(int index, int components, const std::string& what) const {
    if (index < 0 || size_t(index) >= model_.accessors.size()) {
      fail(what + " refers to accessor " + std::to_string(index) + ", which does not exist");
    }
    const tinygltf::Accessor& accessor = model_.accessors[size_t(index)];
    const std::string name = what + " (accessor " + std::to_string(index) + ")";
    const size_t size = size_t(componentSize(accessor.componentType));
    if (size == 0) fail(name + " has an unsupported component type");
    if (componentCount(accessor.type) != components) {
      fail(name + " has " + std::to_string(componentCount(accessor.type)) +
           " components per element, expected " + std::to_string(components));
    }
    if (accessor.count > size_t(UINT32_MAX)) fail(name + " has too many elements");
    const size_t elementSize = size * size_t(components);
    std::vector<T> values(accessor.count * size_t(components), T(0));
    const auto decodeInto = [&](const unsigned char* element, size_t slot) {
      for (int c = 0; c < components; ++c) {
        values[slot * size_t(components) + size_t(c)] = T(decodeComponent(
            element + size * size_t(c), accessor.componentType, accessor.normalized));
      }
    };
    if (accessor.bufferView >= 0) {
      const auto [base, stride] =
          locate(accessor.bufferView, accessor.byteOffset, accessor.count, elementSize, true, name);
      for (size_t i = 0; i < accessor.count; ++i) decodeInto(base + i * stride, i);
    }
    if (accessor.sparse.isSparse) {
      const auto& sparse = accessor.sparse;
      if (sparse.count < 0 || size_t(sparse.count) > accessor.count) {
        fail(name + " has an invalid sparse count");
      }
      const size_t count = size_t(sparse.count);
      const int indexType = sparse.indices.componentType;
      const size_t indexSize = size_t(componentSize(indexType));
      if (indexSize == 0 || indexType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
        fail(name + " has sparse indices of an invalid type");
      }
      const auto [indexBase, indexStride] =
          locate(sparse.indices.bufferView, size_t(std::max(0, sparse.indices.byteOffset)), count,
                 indexSize, false, name + " sparse indices");
      const auto [valueBase, valueStride] =
          locate(sparse.values.bufferView, size_t(std::max(0, sparse.values.byteOffset)), count,
                 elementSize, false, name + " sparse values");
      for (size_t i = 0; i < count; ++i) {
        const double target = decodeComponent(indexBase + i * indexStride, indexType, false);
        if (!(target >= 0 && target < double(accessor.count))) {
          fail(name + " has a sparse index out of range");
        }
        decodeInto(valueBase + i * valueStride, size_t(target));
      }
    }
    return values;
  }

  template <class Vec>
  std::vector<Vec> readVectors(int index, const std::string& what) const {
    constexpr int n = Vec::length();
    const std::vector<float> flat = readAccessor<float>(index, n, what);
    std::vector<Vec> result(flat.size() / size_t(n));
    for (size_t i = 0; i < result.size(); ++i) {
      for (int c = 0; c < n; ++c) result[i][c] = flat[i * size_t(n) + size_t(c)];
    }
    return result;
  }

  // COLOR_0: RGB or RGBA (alpha 1), float or normalized unsigned byte/short (the spec requires
  // "normalized": true; a file that leaves it out is decoded as if it said so).
  std::vector<glm::vec4> readColors(int index, const std::string& what) const {
    if (index < 0 || size_t(index) >= model_.accessors.size())
      fail(what + " refers to accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& accessor = model_.accessors[size_t(index)];
    const int type = accessor.componentType;
    if (type != TINYGLTF_COMPONENT_TYPE_FLOAT && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
      fail(what + " must be float, unsigned byte or unsigned short");
    const int components = componentCount(accessor.type);
    if (components != 3 && components != 4) fail(what + " must be a VEC3 or a VEC4");
    const std::vector<float> flat = readAccessor<float>(index, components, what);
    const float scale = accessor.normalized || type == TINYGLTF_COMPONENT_TYPE_FLOAT ? 1.0f
                        : type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE              ? 1.0f / 255
                                                                                     : 1.0f / 65535;
    std::vector<glm::vec4> colors(flat.size() / size_t(components), glm::vec4(1));
    for (size_t i = 0; i < colors.size(); ++i)
      for (int c = 0; c < components; ++c)
        colors[i][c] = flat[i * size_t(components) + size_t(c)] * scale;
    return colors;
  }

  // ---- Meshes --------------------------------------------------------------------------

  int64_t primitiveMesh(size_t meshIndex, size_t primitiveIndex) {
    int64_t& slot = primitiveMesh_[meshIndex][primitiveIndex];
    if (slot == kNotLoaded) slot = loadPrimitive(meshIndex, primitiveIndex);
    return slot;
  }

  int64_t loadPrimitive(size_t meshIndex, size_t primitiveIndex) {
    const tinygltf::Mesh& source = model_.meshes[meshIndex];
    const tinygltf::Primitive& primitive = source.primitives[primitiveIndex];
    Mesh mesh;
    mesh.name = path_ + ": mesh '" +
                (source.name.empty() ? "#" + std::to_string(meshIndex) : source.name) +
                "' primitive " + std::to_string(primitiveIndex);
    const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      warnOnce(mesh.name + ": points and lines are not rendered, skipped");
      return kSkipped;
    }
    const auto attribute = [&](const char* key) {
      auto it = primitive.attributes.find(key);
      return it == primitive.attributes.end() ? -1 : it->second;
    };
    if (attribute("POSITION") < 0) {
      warnOnce(mesh.name + ": no POSITION attribute, skipped");
      return kSkipped;
    }
    if (!primitive.targets.empty()) warnOnce(mesh.name + ": morph targets are ignored");

    mesh.positions = readVectors<glm::vec3>(attribute("POSITION"), mesh.name + " POSITION");
    const size_t vertexCount = mesh.positions.size();
    const auto readAttribute = [&](const char* key, auto& out) {
      if (attribute(key) < 0) return;
      using Vec = typename std::decay_t<decltype(out)>::value_type;
      out = readVectors<Vec>(attribute(key), mesh.name + " " + key);
      if (out.size() != vertexCount) {
        throw InputError(mesh.name + ": " + key + " has " + std::to_string(out.size()) +
                         " elements but POSITION has " + std::to_string(vertexCount));
      }
    };
    readAttribute("NORMAL", mesh.normals);
    readAttribute("TEXCOORD_0", mesh.uvs);
    readAttribute("TANGENT", mesh.tangents);
    readAttribute("TEXCOORD_1", mesh.uvs1);
    if (attribute("COLOR_0") >= 0) {
      mesh.colors = readColors(attribute("COLOR_0"), mesh.name + " COLOR_0");
      if (mesh.colors.size() != vertexCount)
        throw InputError(mesh.name + ": COLOR_0 has " + std::to_string(mesh.colors.size()) +
                         " elements but POSITION has " + std::to_string(vertexCount));
    }

    std::vector<uint32_t> order;
    if (primitive.indices >= 0) {
      const tinygltf::Accessor* accessor = size_t(primitive.indices) < model_.accessors.size()
                                               ? &model_.accessors[size_t(primitive.indices)]
                                               : nullptr;
      if (accessor && accessor->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          accessor->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          accessor->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        fail(mesh.name + ": indices must be unsigned integers");
      }
      order = readAccessor<uint32_t>(primitive.indices, 1, mesh.name + " indices");
    } else {
      order.resize(vertexCount);
      for (size_t i = 0; i < vertexCount; ++i) order[i] = uint32_t(i);
    }
    mesh.indices = triangulate(order, mode);

    repairNormals(mesh);
    if (!mesh.tangents.empty()) {
      if (mesh.normals.empty()) {
        // glTF: without normals, supplied tangents must be ignored.
        warnOnce(mesh.name + ": TANGENT without NORMAL is ignored");
        mesh.tangents.clear();
      } else {
        for (glm::vec4& t : mesh.tangents) t.w = t.w < 0 ? -1.0f : 1.0f;
      }
    }

    if (primitive.material >= 0) {
      if (size_t(primitive.material) >= model_.materials.size()) {
        fail(mesh.name + ": refers to material " + std::to_string(primitive.material) +
             ", which does not exist");
      }
      mesh.material = primitive.material;
      mesh.alpha = materialAlpha_[size_t(primitive.material)];
      mesh.doubleSided = model_.materials[size_t(primitive.material)].doubleSided;
    } else {
      mesh.material = defaultMaterial();
      mesh.doubleSided = false;  // glTF's default material is single-sided
    }

    validateMesh(mesh);
    content_.meshes.push_back(std::move(mesh));
    return int64_t(content_.meshes.size() - 1);
  }

  static std::vector<uint32_t> triangulate(const std::vector<uint32_t>& order, int mode) {
    if (mode == TINYGLTF_MODE_TRIANGLES) return order;
    std::vector<uint32_t> triangles;
    for (size_t i = 2; i < order.size(); ++i) {
      if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        triangles.insert(triangles.end(), {order[0], order[i - 1], order[i]});
      } else if (i % 2 == 0) {  // strips alternate winding; keep every triangle's the same
        triangles.insert(triangles.end(), {order[i - 2], order[i - 1], order[i]});
      } else {
        triangles.insert(triangles.end(), {order[i - 1], order[i - 2], order[i]});
      }
    }
    return triangles;
  }

  // glTF requires unit normals; exporters still write zero or unnormalised ones. Rescale,
  // and give zero ones the area-weighted normal of the faces around the vertex.
  void repairNormals(Mesh& mesh) const {
    if (mesh.normals.empty()) return;
    std::vector<glm::vec3> faceSum;
    size_t repaired = 0;
    for (size_t v = 0; v < mesh.normals.size(); ++v) {
      glm::vec3& n = mesh.normals[v];
      if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z)) continue;
      const float length = glm::length(n);
      if (length > 0) {
        n /= length;
        continue;
      }
      if (faceSum.empty()) {
        faceSum.assign(mesh.positions.size(), glm::vec3(0));
        for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
          const uint32_t a = mesh.indices[i], b = mesh.indices[i + 1], c = mesh.indices[i + 2];
          if (a >= faceSum.size() || b >= faceSum.size() || c >= faceSum.size()) continue;
          const glm::vec3 area = glm::cross(mesh.positions[b] - mesh.positions[a],
                                            mesh.positions[c] - mesh.positions[a]);
          faceSum[a] += area;
          faceSum[b] += area;
          faceSum[c] += area;
        }
      }
      const float sumLength = glm::length(faceSum[v]);
      n = sumLength > 0 && std::isfinite(sumLength) ? faceSum[v] / sumLength : glm::vec3(0, 0, 1);
      ++repaired;
    }
    if (repaired > 0) {
      warnOnce(mesh.name + ": " + std::to_string(repaired) +
               " zero-length normals replaced by face normals");
    }
  }

  // ---- Materials -----------------------------------------------------------------------

  int defaultMaterial() {
    if (defaultMaterial_ < 0) {
      defaultMaterial_ = int(content_.materials.size());
      content_.materials.push_back(json{{"type", "diffuse"}, {"color", {0.8, 0.8, 0.8}}});
      content_.materialNames.emplace_back();
    }
    return defaultMaterial_;
  }

  std::string wrapMode(int glWrap) const {
    switch (glWrap) {
      case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
        return "clamp";
      case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
        return "mirror";
      default:
        return "periodic";
    }
  }

  // {"texture": absolute path, "wrap": mode} with "texcoord": 1 for the second UV set and
  // "transform" for KHR_texture_transform, or null when the texture has no usable image.
  json textureSpec(int textureIndex, int texCoord, const tinygltf::ExtensionMap& extensions,
                   const std::string& what) {
    if (textureIndex < 0 || size_t(textureIndex) >= model_.textures.size()) {
      fail(what + " refers to texture " + std::to_string(textureIndex) + ", which does not exist");
    }
    const tinygltf::Texture& texture = model_.textures[size_t(textureIndex)];
    if (texture.source < 0 || size_t(texture.source) >= model_.images.size()) {
      warn(what + ": texture " + std::to_string(textureIndex) +
           " has no image relief can read; ignored");
      return nullptr;
    }
    json spec = {{"texture", imagePath(size_t(texture.source))}};
    std::string wrap = "periodic";
    if (texture.sampler >= 0 && size_t(texture.sampler) < model_.samplers.size()) {
      const tinygltf::Sampler& sampler = model_.samplers[size_t(texture.sampler)];
      wrap = wrapMode(sampler.wrapS);
      if (sampler.wrapT != sampler.wrapS) {
        warn(what + ": different wrap modes in u and v are not supported; using " + wrap);
      }
    }
    spec["wrap"] = wrap;
    if (auto it = extensions.find("KHR_texture_transform"); it != extensions.end())
      addTextureTransform(it->second, what, &spec, &texCoord);
    if (texCoord == 1) {
      spec["texcoord"] = 1;
    } else if (texCoord != 0) {
      warn(what + " uses TEXCOORD_" + std::to_string(texCoord) + "; using TEXCOORD_0");
    }
    return spec;
  }

  // KHR_texture_transform as the host's "transform" (u' = a·u + b·v + c, v' = d·u + e·v + f):
  // T(offset) · R(rotation) · S(scale), where R = [cos sin; −sin cos] turns the UVs
  // counter-clockwise as seen with v pointing down. The extension's GLSL listing has the
  // opposite sign; KhronosGroup/glTF issue #1563 corrects it to this one, which three.js,
  // Babylon.js, Blender and the TextureTransformTest sample model agree on.
  // Its texCoord overrides the textureInfo's.
  void addTextureTransform(const tinygltf::Value& ext, const std::string& what, json* spec,
                           int* texCoord) const {
    const auto pair = [&](const char* key, double def) -> std::array<double, 2> {
      if (!ext.Has(key)) return {def, def};
      const tinygltf::Value& v = ext.Get(key);
      if (!v.IsArray() || v.ArrayLen() != 2 || !v.Get(0).IsNumber() || !v.Get(1).IsNumber())
        fail(what + ": KHR_texture_transform " + key + " must be two numbers");
      return {v.Get(0).GetNumberAsDouble(), v.Get(1).GetNumberAsDouble()};
    };
    const std::array<double, 2> offset = pair("offset", 0), scale = pair("scale", 1);
    double rotation = 0;
    if (ext.Has("rotation")) {
      if (!ext.Get("rotation").IsNumber())
        fail(what + ": KHR_texture_transform rotation must be a number");
      rotation = ext.Get("rotation").GetNumberAsDouble();
    }
    if (ext.Has("texCoord") && ext.Get("texCoord").IsInt())
      *texCoord = ext.Get("texCoord").Get<int>();
    if (offset == std::array<double, 2>{0, 0} && scale == std::array<double, 2>{1, 1} &&
        rotation == 0)
      return;
    const double c = std::cos(rotation), s = std::sin(rotation);
    const json matrix = {scale[0] * c,  scale[1] * s, offset[0],
                         -scale[0] * s, scale[1] * c, offset[1]};
    for (const json& v : matrix)
      if (!std::isfinite(v.get<double>()))
        fail(what + ": KHR_texture_transform has non-finite values");
    (*spec)["transform"] = matrix;
  }

  std::string imagePath(size_t index) {
    if (imagePaths_.size() < model_.images.size()) imagePaths_.resize(model_.images.size());
    if (!imagePaths_[index].empty()) return imagePaths_[index];
    const tinygltf::Image& image = model_.images[index];
    fs::path file;
    if (!image.uri.empty()) {  // external file, checked and resolved by the sandbox
      file = sandbox_.fileFor(image.uri);
      if (file.empty()) fail("image " + std::to_string(index) + " has an unchecked URI");
    } else {
      if (image.image.empty()) fail("image " + std::to_string(index) + " has no data");
      try {
        file = cachedEmbeddedImage(image.image, extensionFor(image.mimeType, image.image));
      } catch (const std::exception& e) {
        fail("image " + std::to_string(index) + ": cannot cache the embedded image: " + e.what());
      }
    }
    std::error_code ec;
    fs::path absolute = fs::absolute(file, ec);
    imagePaths_[index] = (ec ? file : absolute).lexically_normal().string();
    return imagePaths_[index];
  }

  // alphaMode, alphaCutoff and the alpha of baseColorFactor × baseColorTexture.
  MeshAlpha alphaOf(const tinygltf::Material& material, int index) {
    const std::string what = "material " + std::to_string(index) +
                             (material.name.empty() ? "" : " '" + material.name + "'");
    MeshAlpha alpha;
    if (material.alphaMode == "MASK") {
      alpha.mode = MeshAlpha::Mode::Mask;
    } else if (material.alphaMode == "BLEND") {
      alpha.mode = MeshAlpha::Mode::Blend;
    } else {
      if (material.alphaMode != "OPAQUE" && !material.alphaMode.empty())
        warn(what + ": unknown alphaMode '" + material.alphaMode + "'; drawn opaque");
      return alpha;
    }
    if (!(material.alphaCutoff >= 0) || !std::isfinite(material.alphaCutoff))
      fail(what + ": alphaCutoff must be a finite number >= 0");
    alpha.cutoff = float(material.alphaCutoff);
    const std::vector<double>& factor = material.pbrMetallicRoughness.baseColorFactor;
    alpha.factor = factor.size() == 4 ? float(factor[3]) : 1.0f;
    if (!std::isfinite(alpha.factor)) fail(what + ": baseColorFactor's alpha is not finite");
    const tinygltf::TextureInfo& base = material.pbrMetallicRoughness.baseColorTexture;
    if (base.index >= 0) {
      alpha.textureSpec =
          textureSpec(base.index, base.texCoord, base.extensions, what + " baseColorTexture");
      alpha.texCoord = base.texCoord;
    }
    return alpha;
  }

  // A textureInfo's texture spec (null when unusable); `what` names it in messages.
  template <class Info>
  json textureOf(const Info& info, const std::string& what) {
    return textureSpec(info.index, info.texCoord, info.extensions, what);
  }

  // baseColorFactor, or baseColorTexture times it ("factor" when not 1).
  json baseColorSpec(const tinygltf::PbrMetallicRoughness& pbr, const std::string& what) {
    std::vector<double> factor = pbr.baseColorFactor;
    factor.resize(4, 1.0);
    const json color = {factor[0], factor[1], factor[2]};
    if (pbr.baseColorTexture.index < 0) return color;
    json texture = textureOf(pbr.baseColorTexture, what + " baseColorTexture");
    if (texture.is_null()) return color;
    if (factor != std::vector<double>{1, 1, 1, 1}) texture["factor"] = factor;
    return texture;
  }

  // The specification's metallic-roughness material, emission added.
  json pbrSpec(const tinygltf::Material& material, const std::string& what) {
    const tinygltf::PbrMetallicRoughness& pbr = material.pbrMetallicRoughness;
    json spec = {{"type", "gltf_pbr"},
                 {"base_color", baseColorSpec(pbr, what)},
                 {"metallic", pbr.metallicFactor},
                 {"roughness", pbr.roughnessFactor}};
    if (pbr.metallicRoughnessTexture.index >= 0) {
      json texture = textureOf(pbr.metallicRoughnessTexture, what + " metallicRoughnessTexture");
      if (!texture.is_null()) spec["metallic_roughness"] = texture;  // G roughness, B metallic
    }
    std::vector<double> emissive = material.emissiveFactor;
    emissive.resize(3, 0.0);
    const double strength =
        numberIn(material.extensions, "KHR_materials_emissive_strength", "emissiveStrength", 1.0);
    if (std::max({emissive[0], emissive[1], emissive[2]}) * strength > 0) {
      spec["emission"] = {emissive[0] * strength, emissive[1] * strength, emissive[2] * strength};
      if (material.emissiveTexture.index >= 0) {
        json texture = textureOf(material.emissiveTexture, what + " emissiveTexture");
        if (!texture.is_null()) spec["emission_texture"] = texture;
      }
    }
    if (material.extensions.count("KHR_materials_ior")) spec["ior"] = materialIor(material, what);
    if (auto it = material.extensions.find("KHR_materials_specular");
        it != material.extensions.end()) {
      spec["specular"] = std::clamp(
          numberIn(material.extensions, "KHR_materials_specular", "specularFactor", 1.0), 0.0, 1.0);
      if (it->second.Has("specularTexture") || it->second.Has("specularColorTexture") ||
          it->second.Has("specularColorFactor"))
        warn(what +
             ": KHR_materials_specular's textures and colour are ignored (its factor is used)");
    }
    return spec;
  }

  // extensions[extension][key] when it is a number, else `def`.
  static double numberIn(const tinygltf::ExtensionMap& extensions, const char* extension,
                         const char* key, double def) {
    auto it = extensions.find(extension);
    if (it == extensions.end() || !it->second.Has(key) || !it->second.Get(key).IsNumber())
      return def;
    return it->second.Get(key).GetNumberAsDouble();
  }

  double materialIor(const tinygltf::Material& material, const std::string& what) const {
    const double ior = numberIn(material.extensions, "KHR_materials_ior", "ior", 1.5);
    if (ior >= 1 && std::isfinite(ior)) return ior;
    warn(what + ": KHR_materials_ior " + std::to_string(ior) + " is below 1; using 1.5");
    return 1.5;
  }

  // KHR_materials_transmission with a factor of at least 0.5 and no texture: relief's glass,
  // tinted by the base colour — an approximation (no diffuse part, no thin walls, no
  // per-texel transmission); null otherwise.
  json transmissionSpec(const tinygltf::Material& material, const std::string& what) {
    auto it = material.extensions.find("KHR_materials_transmission");
    if (it == material.extensions.end()) return nullptr;
    const double factor =
        numberIn(material.extensions, "KHR_materials_transmission", "transmissionFactor", 0.0);
    if (factor < 0.5 || it->second.Has("transmissionTexture")) {
      if (factor > 0)
        warn(what + ": KHR_materials_transmission " +
             (it->second.Has("transmissionTexture") ? std::string("with a texture") : "below 0.5") +
             " is ignored (rendered opaque)");
      return nullptr;
    }
    warn(what +
         ": KHR_materials_transmission is approximated by relief's 'dielectric' (glass "
         "tinted by the base colour)");
    const tinygltf::PbrMetallicRoughness& pbr = material.pbrMetallicRoughness;
    return {
        {"type", "dielectric"},
        {"ior", material.extensions.count("KHR_materials_ior") ? materialIor(material, what) : 1.5},
        {"roughness", pbr.roughnessFactor},
        {"transmittance", baseColorSpec(pbr, what)}};
  }

  json materialSpec(const tinygltf::Material& material, int index) {
    const std::string what = "material " + std::to_string(index) +
                             (material.name.empty() ? "" : " '" + material.name + "'");
    json spec = transmissionSpec(material, what);
    if (spec.is_null()) spec = pbrSpec(material, what);
    // occlusionTexture is not applied: a path tracer computes its own occlusion.
    if (material.normalTexture.index >= 0) {
      json normals = textureOf(material.normalTexture, what + " normalTexture");
      if (!normals.is_null()) {
        if (normals.value("texcoord", 0) != 0)
          warn(what + ": normalTexture uses TEXCOORD_1; normal maps are looked up in TEXCOORD_0");
        normals.erase("texcoord");
        spec = {{"type", "normalmap"},
                {"normals", normals},
                {"scale", material.normalTexture.scale},
                {"material", spec}};
      }
    }
    static const std::set<std::string> mapped = {"KHR_materials_emissive_strength",
                                                 "KHR_materials_ior", "KHR_materials_specular",
                                                 "KHR_materials_transmission"};
    for (const auto& [name, value] : material.extensions) {
      if (name == "KHR_materials_clearcoat")
        warn(what + ": KHR_materials_clearcoat is ignored (no clear coat over glTF materials)");
      else if (!mapped.count(name))
        warn(what + ": extension " + name + " is ignored");
    }
    return spec;
  }

  std::string path_;
  UriSandbox sandbox_;
  tinygltf::Model model_;
  GltfContent content_;
  std::vector<std::vector<int64_t>> primitiveMesh_;  // → content_.meshes, or kSkipped
  std::vector<std::string> imagePaths_;
  std::vector<MeshAlpha> materialAlpha_;  // per glTF material
  int defaultMaterial_ = -1;
};

}  // namespace

GltfContent loadGltf(const std::string& path, const std::vector<std::string>& searchPaths) {
  return GltfImporter(path, searchPaths).run();
}

}  // namespace relief

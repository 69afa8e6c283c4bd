// Implementation of the process, file, glTF and render helpers declared in cli_helpers.h.
// Child processes are plain fork/execv with output redirected to files: no shell (so
// arguments need no quoting) and no pipes (so nothing can deadlock on a full buffer).
#include "support/cli_helpers.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "core/error.h"

namespace relief::test {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------
// Scratch files.

TempDir::TempDir(const std::string& prefix) {
  std::string pattern = (fs::temp_directory_path() / (prefix + "-XXXXXX")).string();
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (!mkdtemp(buffer.data())) {
    ADD_FAILURE() << "mkdtemp(" << pattern << ") failed: " << std::strerror(errno);
    return;
  }
  path_ = fs::path(buffer.data());
}

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::vector<std::string> TempDir::fileNames() const {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(path_, ec))
    if (entry.is_regular_file()) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

void writeTextFile(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) ADD_FAILURE() << "cannot write " << file;
}

std::string readFileBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string inputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

std::string writeSceneFile(const fs::path& file, const nlohmann::json& scene) {
  writeTextFile(file, scene.dump(2) + "\n");
  return file.string();
}

CsvTable readCsv(const std::filesystem::path& file) {
  CsvTable csv;
  const std::string text = readFileBytes(file);
  if (text.empty() || text.back() != '\n') csv.wellFormed = false;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (csv.header.empty()) {
      csv.header = cells;
      continue;
    }
    if (cells.size() != csv.header.size()) {
      csv.wellFormed = false;
      continue;
    }
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size(); ++i) row[csv.header[i]] = cells[i];
    csv.rows.push_back(row);
  }
  return csv;
}

std::map<std::string, std::map<std::string, std::string>> rowsByKey(
    const CsvTable& table, const std::set<std::string>& ignore) {
  std::map<std::string, std::map<std::string, std::string>> out;
  if (table.header.empty()) return out;
  for (const auto& row : table.rows) {
    auto& kept = out[row.at(table.header[0])];
    for (const auto& [column, value] : row)
      if (!ignore.count(column)) kept[column] = value;
  }
  return out;
}

const std::set<std::string>& studyTimingColumns() {
  static const std::set<std::string> columns = {"render_s",
                                                "total_s",
                                                "rays_per_s",
                                                "dicing_s",
                                                "bvh_s",
                                                "peak_memory_bytes",
                                                "process_peak_rss_bytes"};
  return columns;
}

ScopedEnv::ScopedEnv(const char* name, const std::string& value) : name_(name) {
  if (const char* old = std::getenv(name)) old_ = old;
  setenv(name, value.c_str(), 1);
}

ScopedEnv::~ScopedEnv() {
  if (old_)
    setenv(name_, old_->c_str(), 1);
  else
    unsetenv(name_);
}

std::string sourcePath(const std::string& relative) {
  return std::string(RELIEF_SOURCE_DIR) + "/" + relative;
}

std::string hostName() {
  char name[256] = {};
  gethostname(name, sizeof name - 1);
  return name;
}

// ---------------------------------------------------------------------------------------
// Running the relief binary.

std::string ProcessResult::describe() const {
  std::ostringstream s;
  if (timedOut)
    s << "timed out (killed)";
  else if (exited)
    s << "exit " << exitCode;
  else
    s << "killed by signal " << signal << " (" << strsignal(signal) << ")";
  s << "; stderr: \"" << err << "\"";
  if (!out.empty()) s << "; stdout: \"" << out.substr(0, 2000) << "\"";
  return s.str();
}

ReliefProcess::ReliefProcess(const std::vector<std::string>& args, long long fileSizeLimit) {
  // Everything the child needs is prepared before fork(): after it, only async-signal-safe
  // calls (open, dup2, execv, _exit) are allowed in a multithreaded parent.
  std::vector<std::string> words;
  words.push_back(RELIEF_BINARY);
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const std::string outPath = (capture_ / "stdout").string();
  const std::string errPath = (capture_ / "stderr").string();
  sigset_t none;
  sigemptyset(&none);

  pid_ = fork();
  if (pid_ == 0) {
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) _exit(126);
    dup2(in, STDIN_FILENO);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGTERM, SIG_DFL);
    signal(SIGINT, SIG_DFL);
    if (fileSizeLimit >= 0) {
      const struct rlimit limit = {rlim_t(fileSizeLimit), rlim_t(fileSizeLimit)};
      if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(125);
      signal(SIGXFSZ, SIG_IGN);  // ignored stays ignored across execv
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (pid_ < 0) ADD_FAILURE() << "fork failed: " << std::strerror(errno);
}

ReliefProcess::~ReliefProcess() {
  if (running()) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
    reaped_ = true;
  }
}

bool ReliefProcess::sendSignal(int sig) {
  return running() && kill(pid_, sig) == 0;
}

bool ReliefProcess::waitForSignalHandler(int sig, double timeoutSeconds) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutSeconds);
  const std::string statusPath = "/proc/" + std::to_string(pid_) + "/status";
  while (running() && std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid_, &status_, WNOHANG) == pid_) {
      reaped_ = true;
      return false;
    }
    std::ifstream status(statusPath);
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("SigCgt:", 0) != 0) continue;
      const unsigned long long caught = std::stoull(line.substr(7), nullptr, 16);
      if ((caught >> (sig - 1)) & 1ull) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

ProcessResult ReliefProcess::wait(double timeoutSeconds) {
  ProcessResult result;
  if (pid_ <= 0) return result;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutSeconds);
  while (!reaped_) {
    const pid_t done = waitpid(pid_, &status_, WNOHANG);
    if (done == pid_) {
      reaped_ = true;
      break;
    }
    if (done < 0 && errno != EINTR) {
      ADD_FAILURE() << "waitpid failed: " << std::strerror(errno);
      return result;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
      reaped_ = true;
      result.timedOut = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  result.exited = !result.timedOut && WIFEXITED(status_);
  if (result.exited) result.exitCode = WEXITSTATUS(status_);
  if (WIFSIGNALED(status_)) result.signal = WTERMSIG(status_);
  result.out = readFileBytes(capture_ / "stdout");
  result.err = readFileBytes(capture_ / "stderr");
  return result;
}

ProcessResult runRelief(const std::vector<std::string>& args, double timeoutSeconds) {
  ReliefProcess process(args);
  return process.wait(timeoutSeconds);
}

std::vector<std::string> smallDefaultRenderArgs(const std::string& out,
                                                const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      "render", sourcePath("scenes/default.json"), "-o", out, "--res", "48x32", "--spp", "4",
      "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

bool renderSmallDefault(const std::string& out, const std::vector<std::string>& extra) {
  const ProcessResult r = runRelief(smallDefaultRenderArgs(out, extra));
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  return r.exited && r.exitCode == 0;
}

ProcessResult runReliefWithFileSizeLimit(const std::vector<std::string>& args, long long bytes,
                                         double timeoutSeconds) {
  ReliefProcess process(args, bytes);
  return process.wait(timeoutSeconds);
}

// ---------------------------------------------------------------------------------------
// glTF files.

namespace {

// An accessor of float vectors (`type`: TINYGLTF_TYPE_VEC2, VEC3) over a new view of `values`.
template <class Vec>
tinygltf::Accessor floatAccessor(tinygltf::Model& model, const std::vector<Vec>& values, int type) {
  tinygltf::Accessor accessor;
  accessor.bufferView = appendGltfView(model, values.data(), values.size() * sizeof(Vec),
                                       TINYGLTF_TARGET_ARRAY_BUFFER);
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.type = type;
  accessor.count = values.size();
  return accessor;
}

int appendAccessor(tinygltf::Model& model, const tinygltf::Accessor& accessor) {
  model.accessors.push_back(accessor);
  return int(model.accessors.size() - 1);
}

int appendVec3Accessor(tinygltf::Model& model, const std::vector<glm::vec3>& values) {
  tinygltf::Accessor accessor = floatAccessor(model, values, TINYGLTF_TYPE_VEC3);
  // glTF wants min/max on POSITION; they are left out when a value is not finite, because
  // JSON cannot spell NaN and the point of such a file is to reach the mesh validation.
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  bool finite = true;
  for (const auto& v : values) {
    finite = finite && std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  if (finite && !values.empty()) {
    accessor.minValues = {lo.x, lo.y, lo.z};
    accessor.maxValues = {hi.x, hi.y, hi.z};
  }
  return appendAccessor(model, accessor);
}

int appendVec2Accessor(tinygltf::Model& model, const std::vector<glm::vec2>& values) {
  return appendAccessor(model, floatAccessor(model, values, TINYGLTF_TYPE_VEC2));
}

}  // namespace

int appendGltfView(tinygltf::Model& model, const void* bytes, size_t size, int target) {
  std::vector<unsigned char>& data = model.buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(bytes);
  data.insert(data.end(), p, p + size);
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size() - 1);
}

void writeGltf(const fs::path& file, const GltfMeshData& mesh, bool binary) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "relief tests";
  model.buffers.emplace_back();

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = appendVec3Accessor(model, mesh.positions);
  if (!mesh.normals.empty())
    primitive.attributes["NORMAL"] = appendVec3Accessor(model, mesh.normals);
  if (!mesh.uvs.empty()) primitive.attributes["TEXCOORD_0"] = appendVec2Accessor(model, mesh.uvs);
  tinygltf::Accessor indices;
  indices.bufferView =
      appendGltfView(model, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t),
                     TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  indices.type = TINYGLTF_TYPE_SCALAR;
  indices.count = mesh.indices.size();
  model.accessors.push_back(indices);
  primitive.indices = int(model.accessors.size() - 1);

  if (mesh.doubleSided) {
    tinygltf::Material material;
    material.doubleSided = true;
    model.materials.push_back(material);
    primitive.material = 0;
  }
  tinygltf::Mesh gltfMesh;
  gltfMesh.name = "test mesh";
  gltfMesh.primitives.push_back(primitive);
  model.meshes.push_back(gltfMesh);
  tinygltf::Scene scene;
  const std::vector<glm::mat4> matrices =
      mesh.nodes.empty() ? std::vector<glm::mat4>{glm::mat4(1)} : mesh.nodes;
  for (const glm::mat4& m : matrices) {
    tinygltf::Node node;
    node.mesh = 0;
    node.name = "test node " + std::to_string(model.nodes.size());
    if (m != glm::mat4(1)) node.matrix.assign(&m[0][0], &m[0][0] + 16);
    scene.nodes.push_back(int(model.nodes.size()));
    model.nodes.push_back(node);
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  const bool embedImages = true, embedBuffers = true, prettyPrint = true;
  if (!writer.WriteGltfSceneToFile(&model, file.string(), embedImages, embedBuffers, prettyPrint,
                                   binary))
    ADD_FAILURE() << "tinygltf could not write " << file;
}

GltfMeshData cubeMesh(float halfSize) {
  GltfMeshData m;
  // Each face: its normal n and two in-face axes a, b.
  const glm::vec3 normals[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  for (const glm::vec3& n : normals) {
    const glm::vec3 a = std::abs(n.y) > 0.5f ? glm::vec3(0, 0, n.y) : glm::vec3(-n.z, 0, n.x);
    const glm::vec3 b = glm::cross(n, a);
    const uint32_t base = uint32_t(m.positions.size());
    const glm::vec3 corners[4] = {n - a - b, n + a - b, n + a + b, n - a + b};
    for (const auto& c : corners) {
      m.positions.push_back(c * halfSize);
      m.normals.push_back(n);
    }
    // b = n × a gives a × b = n, so (n − a − b, n + a − b, n + a + b) has edges 2a and
    // 2a + 2b whose cross product 4 a × b points out of the cube.
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return m;
}

// ---------------------------------------------------------------------------------------
// Rendering through the C++ API.

nlohmann::json noiseReliefPlaneScene(const nlohmann::json& render) {
  using nlohmann::json;
  return {{"render", render},
          {"camera", {{"position", {0, 2, 3}}, {"look_at", {0, 0, 0}}}},
          {"materials",
           {{"floor",
             {{"type", "diffuse"},
              {"relief", {{"height", {{"type", "noise"}, {"frequency", 8}}}, {"scale", 0.05}}}}}}},
          {"lights", json::array({{{"type", "point"}, {"position", {0, 3, 0}}}})},
          {"objects", json::array({{{"type", "plane"}, {"size", 4}, {"material", "floor"}}})}};
}

nlohmann::json smallValidScene() {
  using nlohmann::json;
  return {
      {"render", {{"width", 16}, {"height", 16}, {"spp", 1}}},
      {"camera", {{"position", {0, 2, 4}}, {"look_at", {0, 0, 0}}}},
      {"materials", {{"floor", {{"type", "diffuse"}, {"color", 0.5}}}}},
      {"lights", json::array({{{"type", "point"}, {"position", {0, 3, 0}}, {"intensity", 10}}})},
      {"objects", json::array({{{"type", "plane"}, {"size", 4}, {"material", "floor"}}})},
  };
}

nlohmann::json bumpyBallScene(int width, int height, int spp, const std::string& integrator,
                              double reliefScale) {
  using nlohmann::json;
  json ball = {{"type", "diffuse"}, {"color", {0.3, 0.5, 0.8}}};
  if (reliefScale > 0)
    ball["relief"] = {{"height", {{"type", "bumps"}, {"frequency", 6}, {"radius", 0.4}}},
                      {"scale", reliefScale}};
  return json{
      {"render", {{"width", width}, {"height", height}, {"spp", spp}, {"integrator", integrator}}},
      {"camera", {{"position", {0, 0.8, 3}}, {"look_at", {0, 0.5, 0}}, {"fov", 40}}},
      {"materials", {{"ball", ball}, {"floor", {{"type", "diffuse"}, {"color", 0.6}}}}},
      {"lights",
       {{{"type", "directional"}, {"direction", {-0.5, -0.7, -0.4}}, {"irradiance", 2.5}},
        {{"type", "environment"}, {"radiance", 0.2}}}},
      {"objects",
       {{{"type", "plane"}, {"size", 6}, {"material", "floor"}},
        {{"type", "sphere"},
         {"radius", 0.5},
         {"segments", 24},
         {"rings", 12},
         {"position", {0, 0.5, 0}},
         {"material", "ball"}}}}};
}

bool bitIdentical(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels &&
         a.pixels.size() == b.pixels.size() &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

size_t differingValues(const Image& a, const Image& b) {
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i)
    n += std::memcmp(&a.pixels[i], &b.pixels[i], sizeof(float)) != 0;
  return n;
}

RenderResult renderSceneJson(const nlohmann::json& scene, const TempDir& dir,
                             const SceneOverrides& overrides) {
  const std::string path = writeSceneFile(dir / "scene.json", scene);
  Scene loaded = loadScene(path, overrides);
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(loaded, options);
  RenderResult result;
  result.image = renderer.render(&result.stats);
  return result;
}

float channel(const Image& image, int x, int y, const std::string& name) {
  const int c = image.channelIndex(name);
  if (c < 0) {
    ADD_FAILURE() << "image has no channel '" << name << "'";
    return std::numeric_limits<float>::quiet_NaN();
  }
  return image.at(x, y, c);
}

}  // namespace relief::test

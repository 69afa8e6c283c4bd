// Helpers for the renderer and command-line tests: run the relief binary (RELIEF_BINARY)
// as a child process and capture its exit status and output, scratch folders that clean up
// after themselves, scene JSON and small glTF files written on the fly, and a one-call
// render through the C++ API (loadScene + Renderer) for tests that check pixel values.
#pragma once
#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <glm/glm.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "image/image.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace tinygltf {
class Model;
}

namespace relief::test {

// ---------------------------------------------------------------------------------------
// Scratch files.

// A fresh folder under std::filesystem::temp_directory_path(), removed (recursively) by
// the destructor. Each instance gets its own folder, so tests never see each other's files.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "relief-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  // Names of the regular files directly inside the folder, sorted (to spot stray temporaries).
  std::vector<std::string> fileNames() const;

 private:
  std::filesystem::path path_;
};

// Sets an environment variable for one scope (a relief child started meanwhile inherits it),
// then restores it, or unsets it when it was not set. As a fixture's member after its TempDir,
// XDG_CACHE_HOME this way keeps baked normal maps in the test's scratch folder.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value);
  ~ScopedEnv();
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

void writeTextFile(const std::filesystem::path& file, const std::string& text);
// The whole file as bytes; empty when it cannot be read (use exists() to tell apart).
std::string readFileBytes(const std::filesystem::path& file);
// The message of the InputError `f` throws; "(no InputError)" when it throws none.
std::string inputErrorOf(const std::function<void()>& f);
// Writes `scene` as pretty-printed JSON to `file` and returns file.string().
std::string writeSceneFile(const std::filesystem::path& file, const nlohmann::json& scene);
// RELIEF_SOURCE_DIR + "/" + relative, e.g. sourcePath("scenes/default.json").
std::string sourcePath(const std::string& relative);
// This machine's name, as relief writes it into the lock files it holds.
std::string hostName();

// A CSV file as relief writes them (a header line, comma-separated cells, no quoting).
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  bool wellFormed = true;  // every line complete, every row as wide as the header
};
CsvTable readCsv(const std::filesystem::path& file);
// The rows by their first column, without the columns in `ignore` (timings, say), so two runs'
// tables compare with ==.
std::map<std::string, std::map<std::string, std::string>> rowsByKey(
    const CsvTable& table, const std::set<std::string>& ignore = {});
// The columns of relief study's results.csv that measure time or memory: they differ between
// two runs of the same study, unlike everything else in a row.
const std::set<std::string>& studyTimingColumns();

// ---------------------------------------------------------------------------------------
// Running the relief binary.

struct ProcessResult {
  bool exited = false;    // ended through exit() / return from main
  int exitCode = -1;      // valid when exited
  int signal = 0;         // the signal that killed it, when !exited
  bool timedOut = false;  // we killed it after the timeout
  std::string out, err;   // everything it printed
  // One line for assertion messages: "exit 2; stderr: ...".
  std::string describe() const;
};

// A relief child process whose stdout/stderr go to files in a private folder (no pipes, so
// a chatty child can never block). The destructor kills (SIGKILL) and reaps it if it is
// still running, so a failing test leaves nothing behind.
class ReliefProcess {
 public:
  // fileSizeLimit >= 0: the child runs under RLIMIT_FSIZE of that many bytes with SIGXFSZ
  // ignored, so a write() past it fails with EFBIG, as on a full disk (no root, no mounts).
  // Its captured stdout/stderr count too: keep the limit above what it prints.
  explicit ReliefProcess(const std::vector<std::string>& args, long long fileSizeLimit = -1);
  ~ReliefProcess();
  ReliefProcess(const ReliefProcess&) = delete;
  ReliefProcess& operator=(const ReliefProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !reaped_; }
  // Sends `sig` to the child; false when it has already been reaped or kill() failed.
  bool sendSignal(int sig);
  // Waits until the child has installed a handler for `sig` (Linux: the SigCgt mask in
  // /proc/<pid>/status), so a signal sent afterwards is handled rather than fatal. False
  // when it exits or the timeout passes first.
  bool waitForSignalHandler(int sig, double timeoutSeconds);
  // Waits up to timeoutSeconds, then kills it with SIGKILL (timedOut = true).
  ProcessResult wait(double timeoutSeconds);

 private:
  TempDir capture_{"relief-proc"};
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

// Runs `relief args...` to completion (killed after timeoutSeconds).
ProcessResult runRelief(const std::vector<std::string>& args, double timeoutSeconds = 60);
// The small render the determinism and merge tests repeat and split: `relief render
// scenes/default.json -o out --res 48x32 --spp 4 --quiet` followed by `extra`.
std::vector<std::string> smallDefaultRenderArgs(const std::string& out,
                                                const std::vector<std::string>& extra = {});
// Runs it; fails the calling test unless relief exits 0, and returns whether it did.
bool renderSmallDefault(const std::string& out, const std::vector<std::string>& extra = {});
// The same on a "full disk": no file may grow beyond `bytes` (see ReliefProcess).
ProcessResult runReliefWithFileSizeLimit(const std::vector<std::string>& args, long long bytes,
                                         double timeoutSeconds = 60);

// ---------------------------------------------------------------------------------------
// glTF files, written with tinygltf's writer.

struct GltfMeshData {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // empty or one per position
  std::vector<glm::vec2> uvs;      // empty or one per position (TEXCOORD_0)
  std::vector<uint32_t> indices;
  std::vector<glm::mat4> nodes;  // one node per matrix, all drawing the mesh; empty: one, identity
  // true: a material with doubleSided, for views from inside (glTF culls single-sided back faces
  // for the camera, and a mesh without a material is single-sided).
  bool doubleSided = false;
};

// One mesh, its node(s), no camera, no lights, no material. `binary` selects .glb; a .gltf
// gets its buffer embedded as a data: URI, so the file stands alone. Fails the calling test
// (gtest ADD_FAILURE) when tinygltf cannot write it.
void writeGltf(const std::filesystem::path& file, const GltfMeshData& mesh, bool binary);

// Appends `size` bytes to buffer 0 of `model` (after padding it to 4 bytes) as a new buffer view
// with `target`; returns the view's index.
int appendGltfView(tinygltf::Model& model, const void* bytes, size_t size, int target = 0);

// An axis-aligned cube of half-size `halfSize` around the origin: 24 vertices (flat normals
// per face), 12 outward-facing triangles.
GltfMeshData cubeMesh(float halfSize = 0.5f);

// ---------------------------------------------------------------------------------------
// Rendering through the C++ API.

// A small test scene: a diffuse ball on a floor under a sun and a sky. With reliefScale > 0
// the ball carries procedural bumps of that height (scene units); 0 leaves it smooth.
nlohmann::json bumpyBallScene(int width, int height, int spp, const std::string& integrator,
                              double reliefScale);
// The dicing tests' scene: a 4 × 4 plane under a point light, seen from (0, 2, 3), its diffuse
// material given noise relief (frequency 8, scale 0.05); `render` is the whole render block.
nlohmann::json noiseReliefPlaneScene(const nlohmann::json& render);
// A scene that renders (16×16, 1 spp: a grey plane under a point light), for tests that break
// one thing in it.
nlohmann::json smallValidScene();

struct RenderResult {
  Image image;
  RenderStats stats;
};

// Writes `scene` to <dir>/scene.json, loads it (paths in it resolve against dir) with
// `overrides`, and renders it quietly on all cores.
RenderResult renderSceneJson(const nlohmann::json& scene, const TempDir& dir,
                             const SceneOverrides& overrides = {});

// Same size, channels and pixel bytes (NaN == NaN, -0 != +0): truly bit-identical.
bool bitIdentical(const Image& a, const Image& b);
// How many pixel values differ in their bytes (over the common length).
size_t differingValues(const Image& a, const Image& b);

// Channel value by name; fails the test (and returns NaN) when the channel is missing.
float channel(const Image& image, int x, int y, const std::string& name);

}  // namespace relief::test

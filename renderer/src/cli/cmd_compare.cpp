// `relief compare SCENE -o DIR`: the same scene once per relief method — same camera, lights,
// spp and seed — each measured against the displacement render: compare.json and compare.png.
// A scene with a "compare" block renders its variants instead (different models, e.g. the
// bake round trip), each measured against the variant it names as the reference.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.h"
#include "compare/flip.h"
#include "compare/metrics.h"
#include "compare/still.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "image/image_io.h"
#include "render/renderer.h"

namespace fs = std::filesystem;

namespace relief::cli {

namespace {

struct CompareCommand {
  SceneOptions scene;
  std::string outDir;
  std::string methods = "none,bump,normal,parallax,pom,hybrid,displacement";
  CLI::Option* methodsOption = nullptr;
};

struct MethodRun {
  std::string name;
  Image image;
  RenderStats stats;
  double totalSeconds = 0;
  MemoryAccount memory;  // what the method keeps: geometry, Embree, dicing, textures
  bool dices = false;
  size_t processPeak = 0;
  ImageErrors errors;
  FlipResult flip;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// File names for a run: "low + baked map" → "low-baked-map".
std::string fileStem(const std::string& name) {
  std::string out;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      out += c;
    } else if (!out.empty() && out.back() != '-') {
      out += '-';
    }
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "run" : out;
}

// What to render: a name and how to load its scene. The reference comes first.
struct Job {
  std::string name;
  std::function<Scene()> load;
};

// A scene with a "compare" block renders once per variant instead of once per method:
//   "compare": {"reference": "high poly",
//               "variants": [{"name": "high poly", "objects": [...]}, ...]}
// Each variant is the scene with its own objects added to the shared "objects" (which may be
// absent). This is how two *models* are compared, e.g. LOW + a baked map against HIGH.
std::vector<Job> variantJobs(const CompareCommand& cmd, const nlohmann::json& root,
                             std::string* referenceName) {
  const std::string& path = cmd.scene.scene;
  const nlohmann::json& block = root["compare"];
  if (!block.is_object() || !block.contains("variants") || !block["variants"].is_array() ||
      block["variants"].empty())
    throw InputError(path + ": \"compare\" needs a non-empty \"variants\" array");
  if (!block.contains("reference") || !block["reference"].is_string())
    throw InputError(path + ": \"compare\" needs \"reference\": the name of one variant");
  *referenceName = block["reference"].get<std::string>();
  std::vector<Job> jobs;
  const std::string baseDir = fs::path(path).parent_path().string();
  for (size_t i = 0; i < block["variants"].size(); ++i) {
    const nlohmann::json& v = block["variants"][i];
    const std::string where = path + ": compare.variants[" + std::to_string(i) + "]";
    if (!v.is_object() || !v.contains("name") || !v["name"].is_string())
      throw InputError(where + ": a variant needs a \"name\"");
    if (!v.contains("objects") || !v["objects"].is_array())
      throw InputError(where + ": a variant needs an \"objects\" array");
    nlohmann::json scene = root;
    scene.erase("compare");
    if (!scene.contains("objects")) scene["objects"] = nlohmann::json::array();
    for (const auto& o : v["objects"]) scene["objects"].push_back(o);
    const std::string name = v["name"].get<std::string>();
    for (const auto& j : jobs) {
      if (j.name == name) throw InputError(where + ": two variants are named '" + name + "'");
      if (fileStem(j.name) == fileStem(name))
        throw InputError(where + ": variants '" + j.name + "' and '" + name +
                         "' would share the file name " + fileStem(name) + ".exr");
    }
    if (fileStem(name) == "compare")
      throw InputError(where + ": a variant may not be named 'compare' (compare.png is the still)");
    const SceneOverrides overrides = cmd.scene.overrides();
    Job job{name, [scene, name, path, baseDir, overrides] {
              return loadSceneJson(scene, path + " [" + name + "]", baseDir, overrides);
            }};
    if (name == *referenceName) {
      jobs.insert(jobs.begin(), std::move(job));
    } else {
      jobs.push_back(std::move(job));
    }
  }
  if (jobs.front().name != *referenceName)
    throw InputError(path + ": compare.reference '" + *referenceName + "' names no variant");
  return jobs;
}

std::vector<Job> methodJobs(const CompareCommand& cmd) {
  std::vector<std::string> methods = splitList(cmd.methods);
  if (methods.empty()) throw InputError("--methods: no method given");
  for (const auto& m : methods) parseReliefMethod(m);  // throws with the list of valid names
  // The reference is always rendered; it leads the list so the others can be scored at once.
  methods.erase(std::remove(methods.begin(), methods.end(), "displacement"), methods.end());
  methods.insert(methods.begin(), "displacement");
  std::vector<Job> jobs;
  for (const auto& method : methods) {
    SceneOptions opts = cmd.scene;
    opts.relief = method;
    jobs.push_back({method, [opts] {
                      Scene scene = opts.load();
                      if (!scene.hasRelief())
                        throw InputError(
                            scene.path +
                            ": no material has a \"relief\", so every method renders the same");
                      return scene;
                    }});
  }
  return jobs;
}

int runCompare(const CompareCommand& cmd) {
  std::string referenceName = "displacement";
  std::vector<Job> jobs;
  bool variants = false;
  const std::string ext = fs::path(cmd.scene.scene).extension().string();
  if (ext == ".json") {
    const nlohmann::json root = readSceneJson(cmd.scene.scene);
    variants = root.is_object() && root.contains("compare");
  }
  if (variants) {
    if (cmd.methodsOption && cmd.methodsOption->count())
      throw InputError(cmd.scene.scene +
                       ": --methods does not apply to a scene with \"compare\" variants");
    jobs = variantJobs(cmd, readSceneJson(cmd.scene.scene), &referenceName);
  } else {
    jobs = methodJobs(cmd);
  }

  std::error_code ec;
  fs::create_directories(cmd.outDir, ec);
  if (ec || !fs::is_directory(cmd.outDir))
    throw InputError(cmd.outDir + ": cannot create the output folder");

  // Every file this comparison writes, none of which may be a file a scene reads.
  std::vector<std::string> outputs = {(fs::path(cmd.outDir) / "compare.json").string(),
                                      (fs::path(cmd.outDir) / "compare.png").string()};
  for (const auto& job : jobs)
    for (const char* ext : {".exr", ".png"})
      outputs.push_back(
          (fs::path(cmd.outDir) / ((variants ? fileStem(job.name) : job.name) + ext)).string());

  std::vector<MethodRun> runs;
  for (const auto& job : jobs) {
    const auto start = std::chrono::steady_clock::now();
    Scene scene = job.load();
    {
      std::vector<std::string> inputs = {cmd.scene.scene};
      if (scene.resources) {
        const std::vector<std::string> files = scene.resources->inputFiles();
        inputs.insert(inputs.end(), files.begin(), files.end());
      }
      for (const std::string& out : outputs) refuseOutputOverInput(out, inputs, "-o " + cmd.outDir);
    }
    RenderOptions ro;
    ro.threads = cmd.scene.threads;
    ro.quiet = cmd.scene.quiet;
    MethodRun run;
    run.name = job.name;
    {
      Renderer renderer(scene, ro);
      run.image = renderer.render(&run.stats);
      run.memory = renderer.memory();
      run.dices = reliefDicesGeometry(scene.render.relief);
    }
    run.totalSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    run.processPeak = peakMemoryBytes();
    const std::string stem = variants ? fileStem(job.name) : job.name;
    writeImage(run.image, (fs::path(cmd.outDir) / (stem + ".exr")).string());
    writeImage(run.image, (fs::path(cmd.outDir) / (stem + ".png")).string());
    if (!cmd.scene.quiet)
      std::fprintf(stderr, "relief: %-12s %7.2f s render, %zu triangles\n", job.name.c_str(),
                   run.stats.renderSeconds, run.stats.triangles);
    runs.push_back(std::move(run));
  }
  const Image& reference = runs.front().image;
  for (auto& run : runs) {
    run.errors = compareImages(reference, run.image);
    run.flip = flip(reference, run.image);
  }

  nlohmann::json j;
  j["scene"] = cmd.scene.scene;
  j["reference"] = referenceName;
  j["width"] = reference.width;
  j["height"] = reference.height;
  for (const auto& run : runs) {
    const double rays = double(run.stats.rays.total());
    j[variants ? "variants" : "methods"][run.name] = {
        {"render_s", run.stats.renderSeconds},
        {"total_s", run.totalSeconds},
        {"rays_per_s", run.stats.renderSeconds > 0 ? rays / run.stats.renderSeconds : 0.0},
        {"triangles", run.stats.triangles},
        {"peak_memory_bytes", run.memory.total()},
        {"process_peak_rss_bytes", run.processPeak},
        {"rmse", run.errors.rmse},
        {"relmse", run.errors.relmse},
        {"flip", run.errors.flip},
        {"psnr", run.errors.psnr},
        {"silhouette_pixels", run.errors.silhouettePixels},
        {"silhouette_iou", run.errors.silhouetteIou},
        {"coverage_pixels", run.errors.coveragePixels},
        {"coverage_iou", run.errors.coverageIou},
        {"interior_rmse", run.errors.interiorRmse},
        {"interior_pixels", run.errors.interiorPixels},
        {"black_pixels", run.errors.blackPixels},
        {"nan_pixels", run.errors.nanPixels},
        {"energy", run.errors.energy},
        {"dicing_s", run.stats.dicing.seconds},
        {"bvh_s", run.stats.bvhSeconds},
        {"spp", run.stats.spp}};
    j[variants ? "variants" : "methods"][run.name].update(
        memoryAndDicingKeys(run.memory, run.stats.dicing, run.dices));
  }
  const std::string jsonPath = (fs::path(cmd.outDir) / "compare.json").string();
  writeFileAtomically(jsonPath, j.dump(2) + "\n");

  // The still: reference last, so the eye reads from the fakes to the truth.
  std::vector<StillColumn> columns;
  for (size_t i = 1; i <= runs.size(); ++i) {
    const MethodRun& run = runs[i % runs.size()];
    StillColumn c;
    const bool isReference = i == runs.size();
    c.title = isReference ? run.name + " (reference)" : run.name;
    // Short lines: a column may be only a couple of hundred pixels wide.
    c.caption.push_back(fmt("%.2f s render", run.stats.renderSeconds) +
                        fmt(" (%.2f s total)", run.totalSeconds));
    c.caption.push_back(std::to_string(run.stats.triangles) + " triangles");
    if (!isReference) {
      c.caption.push_back("FLIP " + fmt("%.4f", run.errors.flip) + "  RMSE " +
                          fmt("%.4f", run.errors.rmse));
      c.caption.push_back("silhouette IoU " + fmt("%.4f", run.errors.silhouetteIou));
      c.caption.push_back("interior RMSE " + fmt("%.4f", run.errors.interiorRmse));
      c.flipMap = &run.flip.map;
    }
    c.image = &run.image;
    columns.push_back(c);
  }
  const std::string heading = "relief compare: " + fs::path(cmd.scene.scene).filename().string() +
                              ", " + std::to_string(reference.width) + "x" +
                              std::to_string(reference.height) + ", " +
                              std::to_string(runs.front().stats.spp) + " spp";
  writeComparisonStill(columns, reference, heading,
                       (fs::path(cmd.outDir) / "compare.png").string());
  if (!cmd.scene.quiet)
    std::fprintf(stderr, "relief: wrote %s/compare.png and compare.json\n", cmd.outDir.c_str());
  return 0;
}

}  // namespace

Command addCompare(CLI::App& app) {
  auto cmd = std::make_shared<CompareCommand>();
  CLI::App* sub = app.add_subcommand(
      "compare", "render once per relief method and compare against displacement");
  cmd->scene.add(*sub, true);
  sub->add_option("-o,--output", cmd->outDir, "output folder")->required();
  cmd->methodsOption =
      sub->add_option("--methods", cmd->methods,
                      "comma-separated: none,bump,normal,parallax,pom,hybrid,displacement");
  return [cmd] { return runCompare(*cmd); };
}

}  // namespace relief::cli

#include "compare/compare_job.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "compare/compare_page.h"
#include "compare/flip.h"
#include "compare/layered_exr.h"
#include "compare/metrics.h"
#include "compare/still.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "image/image_io.h"
#include "render/render_stats.h"
#include "render/renderer.h"

namespace fs = std::filesystem;

namespace relief {

namespace {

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
  std::vector<uint8_t> mismatch;  // mismatchClasses against the reference (the still and page)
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
  return formatString(f, v);
}

// Loading builds normal maps from height fields: on the comparison's cores.
template <class Load>
Scene loadOnThreads(int threads, Load&& load) {
  if (threads == 0) return load();
  Scene scene;
  tbb::task_arena(threads).execute([&] { scene = load(); });
  return scene;
}

std::vector<CompareRun> variantRuns(const CompareJobOptions& options, const nlohmann::json& root,
                                    std::string* referenceName) {
  const std::string& path = options.scene.scene;
  const nlohmann::json& block = root["compare"];
  if (!block.is_object() || !block.contains("variants") || !block["variants"].is_array() ||
      block["variants"].empty())
    throw InputError(path + ": \"compare\" needs a non-empty \"variants\" array");
  if (!block.contains("reference") || !block["reference"].is_string())
    throw InputError(path + ": \"compare\" needs \"reference\": the name of one variant");
  *referenceName = block["reference"].get<std::string>();
  std::vector<CompareRun> runs;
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
    for (const auto& r : runs) {
      if (r.name == name) throw InputError(where + ": two variants are named '" + name + "'");
      if (compareFileStem(r.name) == compareFileStem(name))
        throw InputError(where + ": variants '" + r.name + "' and '" + name +
                         "' would share the file name " + compareFileStem(name) + ".exr");
    }
    if (compareFileStem(name) == "compare")
      throw InputError(where + ": a variant may not be named 'compare' (compare.png is the still)");
    const SceneOverrides overrides = options.scene.overrides();
    const int threads = options.scene.threads;
    CompareRun run{name, [scene, name, path, baseDir, overrides, threads] {
                     return loadOnThreads(threads, [&] {
                       return loadSceneJson(scene, path + " [" + name + "]", baseDir, overrides);
                     });
                   }};
    if (name == *referenceName) {
      runs.insert(runs.begin(), std::move(run));
    } else {
      runs.push_back(std::move(run));
    }
  }
  if (runs.front().name != *referenceName)
    throw InputError(path + ": compare.reference '" + *referenceName + "' names no variant");
  return runs;
}

std::vector<CompareRun> methodRuns(const CompareJobOptions& options) {
  std::vector<std::string> methods = splitList(options.methods);
  if (methods.empty()) throw InputError("--methods: no method given");
  for (const auto& m : methods) parseReliefMethod(m);  // throws with the list of valid names
  // The reference is always rendered; it leads the list so the others can be scored at once.
  methods.erase(std::remove(methods.begin(), methods.end(), "displacement"), methods.end());
  methods.insert(methods.begin(), "displacement");
  std::vector<CompareRun> runs;
  for (const auto& method : methods) {
    SceneRequest request = options.scene;
    request.relief = method;
    runs.push_back({method, [request] {
                      Scene scene = request.load();
                      if (!scene.hasRelief() && !scene.hasAuthoredNormalMaps())
                        throw InputError(
                            scene.path +
                            ": no material has a \"relief\", so every method renders the same");
                      return scene;
                    }});
  }
  return runs;
}

std::string runStem(const ComparePlan& plan, const std::string& name) {
  return plan.variants ? compareFileStem(name) : name;
}

// Every file this comparison writes, none of which may be a file a scene reads.
std::vector<std::string> outputFiles(const CompareJobOptions& options, const ComparePlan& plan) {
  std::vector<std::string> outputs;
  for (const char* file : {"compare.json", "compare.png", "compare.html", "compare.exr"})
    outputs.push_back((fs::path(options.outDir) / file).string());
  for (const auto& run : plan.runs)
    for (const char* ext : {".exr", ".png"})
      outputs.push_back((fs::path(options.outDir) / (runStem(plan, run.name) + ext)).string());
  return outputs;
}

MethodRun renderRun(const CompareJobOptions& options, const ComparePlan& plan,
                    const CompareRun& job, const std::vector<std::string>& outputs) {
  const auto start = std::chrono::steady_clock::now();
  Scene scene = job.load();
  {
    std::vector<std::string> inputs = {options.scene.scene};
    if (scene.resources) {
      const std::vector<std::string> files = scene.resources->inputFiles();
      inputs.insert(inputs.end(), files.begin(), files.end());
    }
    for (const std::string& out : outputs)
      refuseOutputOverInput(out, inputs, "-o " + options.outDir);
  }
  RenderOptions ro;
  ro.threads = options.scene.threads;
  ro.quiet = options.scene.quiet;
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
  const std::string stem = runStem(plan, job.name);
  writeImage(run.image, (fs::path(options.outDir) / (stem + ".exr")).string());
  writeImage(run.image, (fs::path(options.outDir) / (stem + ".png")).string());
  if (!options.scene.quiet)
    std::fprintf(stderr, "relief: %-12s %7.2f s render, %zu triangles\n", job.name.c_str(),
                 run.stats.renderSeconds, run.stats.triangles);
  return run;
}

nlohmann::json runJson(const MethodRun& run) {
  const double rays = double(run.stats.rays.total());
  nlohmann::json j = {
      {"render_s", run.stats.renderSeconds},
      {"total_s", run.totalSeconds},
      {"rays_per_s", run.stats.renderSeconds > 0 ? rays / run.stats.renderSeconds : 0.0},
      {"triangles", run.stats.triangles},
      {"peak_memory_bytes", run.memory.peak()},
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
  j.update(memoryAndDicingKeys(run.memory, run.stats.dicing, run.dices));
  return j;
}

const char* figuresKey(const ComparePlan& plan) {
  return plan.variants ? "variants" : "methods";
}

nlohmann::json compareJson(const CompareJobOptions& options, const ComparePlan& plan,
                           const std::vector<MethodRun>& runs) {
  const Image& reference = runs.front().image;
  nlohmann::json j;
  j["scene"] = options.scene.scene;
  j["reference"] = plan.referenceName;
  j["width"] = reference.width;
  j["height"] = reference.height;
  for (const auto& run : runs) j[figuresKey(plan)][run.name] = runJson(run);
  return j;
}

std::string stillHeading(const CompareJobOptions& options, const std::vector<MethodRun>& runs) {
  const Image& reference = runs.front().image;
  return "relief compare: " + fs::path(options.scene.scene).filename().string() + ", " +
         std::to_string(reference.width) + "x" + std::to_string(reference.height) + ", " +
         std::to_string(runs.front().stats.spp) + " spp";
}

// compare.html: every run with its FLIP map and mismatch classes, and compare.json's figures.
// False (and a note on stderr, and no page left from an earlier run) when the page would be
// over the budget.
bool writeComparePage(const CompareJobOptions& options, const ComparePlan& plan,
                      const std::vector<MethodRun>& runs, const nlohmann::json& figures) {
  const Image& reference = runs.front().image;
  const fs::path page = fs::path(options.outDir) / "compare.html";
  const size_t bytes = comparePageBytes(reference.width, reference.height, runs.size());
  if (bytes > options.pageBudgetBytes) {
    std::error_code ec;
    fs::remove(page, ec);
    std::fprintf(stderr,
                 "relief: note: %s not written: it would be about %zu MB for %zu renders of "
                 "%dx%d, over the page budget of %zu MB (--page-budget); compare.exr holds "
                 "every render\n",
                 page.string().c_str(), bytes >> 20, runs.size(), reference.width, reference.height,
                 options.pageBudgetBytes >> 20);
    return false;
  }
  std::vector<PageRun> pageRuns;
  for (size_t i = 0; i < runs.size(); ++i) {
    PageRun r{runs[i].name, &runs[i].image, nullptr, nullptr};
    if (i > 0) {
      r.flip = &runs[i].flip.map;
      r.mismatch = &runs[i].mismatch;
    }
    pageRuns.push_back(r);
  }
  writeFileAtomically(
      page.string(), comparePage(stillHeading(options, runs), figures, figuresKey(plan), pageRuns));
  return true;
}

// compare.exr: every run as a layer named by its file stem ("bump.R", ...).
void writeCompareExr(const CompareJobOptions& options, const ComparePlan& plan,
                     const std::vector<MethodRun>& runs) {
  std::vector<ExrLayer> layers;
  for (const auto& run : runs) layers.push_back({runStem(plan, run.name), &run.image});
  writeLayeredExr(layers, (fs::path(options.outDir) / "compare.exr").string());
}

// The still: reference last, so the eye reads from the fakes to the truth.
void writeStill(const CompareJobOptions& options, const std::vector<MethodRun>& runs) {
  const Image& reference = runs.front().image;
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
    c.mismatch = &run.mismatch;
    columns.push_back(c);
  }
  writeComparisonStill(columns, reference, stillHeading(options, runs),
                       (fs::path(options.outDir) / "compare.png").string());
}

}  // namespace

std::string compareFileStem(const std::string& name) {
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

ComparePlan planComparison(const CompareJobOptions& options) {
  ComparePlan plan;
  const std::string& path = options.scene.scene;
  if (fs::path(path).extension().string() == ".json") {
    const nlohmann::json root = readSceneJson(path);
    plan.variants = root.is_object() && root.contains("compare");
  }
  if (plan.variants) {
    if (options.methodsGiven)
      throw InputError(path + ": --methods does not apply to a scene with \"compare\" variants");
    plan.runs = variantRuns(options, readSceneJson(path), &plan.referenceName);
  } else {
    plan.runs = methodRuns(options);
  }
  return plan;
}

std::vector<std::string> compareToFolder(const CompareJobOptions& options) {
  const ComparePlan plan = planComparison(options);
  std::error_code ec;
  fs::create_directories(options.outDir, ec);
  if (ec || !fs::is_directory(options.outDir))
    throw InputError(options.outDir + ": cannot create the output folder");
  const std::vector<std::string> outputs = outputFiles(options, plan);
  std::vector<MethodRun> runs;
  for (const auto& job : plan.runs) runs.push_back(renderRun(options, plan, job, outputs));
  const Image& reference = runs.front().image;
  for (auto& run : runs) {
    run.errors = compareImages(reference, run.image);
    run.flip = flip(reference, run.image);
    run.mismatch = mismatchClasses(reference, run.image);
  }
  const nlohmann::json figures = compareJson(options, plan, runs);
  writeFileAtomically((fs::path(options.outDir) / "compare.json").string(), figures.dump(2) + "\n");
  writeStill(options, runs);
  writeCompareExr(options, plan, runs);
  std::vector<std::string> written = {"compare.json", "compare.png", "compare.exr"};
  if (writeComparePage(options, plan, runs, figures)) written.push_back("compare.html");
  return written;
}

}  // namespace relief

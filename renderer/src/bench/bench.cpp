#include "bench/bench.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "render/render_stats.h"
#include "render/renderer.h"

namespace relief {

namespace {

std::string formatFixed(double v) {
  return formatString("%.2f", v);
}

// printf into a string.
void appendf(std::string* out, const char* format, ...) {
  va_list args, copy;
  va_start(args, format);
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string line(size_t(std::max(n, 0)) + 1, '\0');
  std::vsnprintf(line.data(), line.size(), format, args);
  va_end(args);
  line.resize(size_t(std::max(n, 0)));
  *out += line;
}

struct Measured {
  double seconds = 0;
  uint64_t rays = 0;
  double raysPerSecond() const { return seconds > 0 ? double(rays) / seconds : 0; }
};

class Bench {
 public:
  explicit Bench(const BenchOptions& options)
      : options_(options), spp_(options.scene.spp.value_or(4)) {
    render_.threads = options.scene.threads;
    render_.quiet = true;
    threads_ = render_.threads > 0 ? render_.threads : tbb::this_task_arena::max_concurrency();
  }

  int threads() const { return threads_; }
  int spp() const { return spp_; }

  // The scene as the command line asks, with one integrator and relief method.
  Scene load(const std::string& integrator, std::optional<ReliefMethod> relief,
             std::optional<float> dicingRate = std::nullopt) const {
    SceneOverrides ov = options_.scene.overrides();
    ov.spp = spp_;
    ov.integrator = integrator;
    if (relief) ov.relief = relief;
    if (dicingRate) ov.dicingRate = dicingRate;
    return options_.scene.loadWith(ov);
  }

  // The fastest of a few repeats: the figure least disturbed by a shared machine.
  template <class Once>
  Measured best(Once&& once) const {
    Measured m;
    for (int r = 0; r < std::max(1, options_.repeats); ++r) {
      Measured x = once();
      if (m.seconds == 0 || x.seconds < m.seconds) m = x;
    }
    return m;
  }

  Measured timeRender(Renderer& renderer) const {
    return best([&] {
      RenderStats s;
      renderer.render(&s);
      return Measured{s.renderSeconds, s.rays.total()};
    });
  }

  // Embree's share of a render: the rays one pass cast, recorded, then traced again through
  // Embree alone (fastest of the repeats), over that pass's render time (the fastest).
  double embreeShare(Renderer& renderer, const Measured& rendered) const {
    RayRecording recording;
    renderer.setRayRecording(&recording);
    renderer.render(nullptr);
    renderer.setRayRecording(nullptr);
    double replay = 0;
    for (int r = 0; r < std::max(1, options_.repeats); ++r) {
      const double s = renderer.replaySeconds(recording);
      if (replay == 0 || s < replay) replay = s;
    }
    return rendered.seconds > 0 ? replay / rendered.seconds : 0.0;
  }

  // Set-up (dicing, BVH) plus render on one thread over the same on the bench's threads.
  double speedup(const Scene& scene, double setupSeconds, const Measured& rendered) const {
    if (threads_ < 2 || options_.noSpeedup) return 0.0;
    RenderOptions one = render_;
    one.threads = 1;
    one.accel.deviceConfig += ",threads=1";
    double total1 = 0;
    tbb::task_arena single(1);
    single.execute([&] {
      Renderer r(scene, one);
      RenderStats s;
      r.render(&s);
      total1 = s.setupSeconds + s.renderSeconds;
    });
    const double totalN = setupSeconds + rendered.seconds;
    return totalN > 0 ? total1 / totalN : 0.0;
  }

  // Raw Embree and the whitted integrator on one renderer; the scene's size and triangles.
  void measureWhitted(nlohmann::json* out) {
    Scene scene = load("whitted", std::nullopt);
    Renderer renderer(scene, render_);
    triangles_ = renderer.geometry().triangleCount();
    bvh_ = renderer.bvhSeconds();
    raw_ = best([&] {
      Measured m;
      m.seconds = renderer.rawCameraRays(spp_, &m.rays);
      return m;
    });
    whitted_ = timeRender(renderer);
    (*out)["whitted_embree_share"] = embreeShare(renderer, whitted_);
    (*out)["scene"] = scene.path;
    (*out)["width"] = scene.render.width;
    (*out)["height"] = scene.render.height;
  }

  void measurePath(nlohmann::json* out) {
    Scene scene = load("path", std::nullopt);
    Renderer renderer(scene, render_);
    path_ = timeRender(renderer);
    (*out)["path_embree_share"] = embreeShare(renderer, path_);
  }

  // Relief methods on the same scene: cost relative to --relief none, measured in this run.
  void measureReliefMethods(const std::string& integrator, nlohmann::json* out) const {
    double noneSeconds = 0;
    for (const ReliefMethod relief : allReliefMethods()) {
      Scene s = load(integrator, relief);
      Renderer renderer(s, render_);
      const Measured m = timeRender(renderer);
      if (relief == ReliefMethod::None) noneSeconds = m.seconds;
      nlohmann::json j = {{"render_s", m.seconds},
                          {"rays_per_s", m.raysPerSecond()},
                          {"relative_cost", noneSeconds > 0 ? m.seconds / noneSeconds : 1.0},
                          {"embree_share", embreeShare(renderer, m)}};
      if (const double x = speedup(s, renderer.setupSeconds(), m); x > 0) j["speedup"] = x;
      if (reliefDicesGeometry(relief)) {
        j["dicing_s"] = renderer.dicingStats().seconds;
        j["triangles"] = renderer.geometry().triangleCount();
        j["bvh_s"] = renderer.bvhSeconds();
        j["scene_bytes"] = renderer.sceneBytes();
      }
      j.update(memoryAndDicingKeys(renderer.memory(), renderer.dicingStats(),
                                   reliefDicesGeometry(relief)));
      (*out)["methods"][reliefMethodName(relief)] = j;
    }
  }

  // Displacement's set-up per dicing rate: dicing, BVH build, triangles and memory.
  void measureDicingRates(const std::string& integrator, const std::vector<float>& rates,
                          nlohmann::json* out) const {
    (*out)["dicing"] = nlohmann::json::array();
    for (const float rate : rates) {
      Scene s = load(integrator, ReliefMethod::Displacement, rate);
      Renderer renderer(s, render_);
      nlohmann::json d = {{"dicing_rate", rate},
                          {"dicing_s", renderer.dicingStats().seconds},
                          {"bvh_s", renderer.bvhSeconds()},
                          {"triangles", renderer.geometry().triangleCount()},
                          {"scene_bytes", renderer.sceneBytes()}};
      // Not rendered: texture_bytes counts what dicing itself read.
      d.update(memoryAndDicingKeys(renderer.memory(), renderer.dicingStats(), true));
      (*out)["dicing"].push_back(d);
    }
  }

  void addTotals(nlohmann::json* out) const {
    nlohmann::json& o = *out;
    o["spp"] = spp_;
    o["triangles"] = triangles_;
    o["bvh_s"] = bvh_;
    o["raw_rays_per_s"] = raw_.raysPerSecond();
    o["whitted_rays_per_s"] = whitted_.raysPerSecond();
    o["path_rays_per_s"] = path_.raysPerSecond();
    o["whitted_ratio"] =
        raw_.raysPerSecond() > 0 ? whitted_.raysPerSecond() / raw_.raysPerSecond() : 0.0;
    o["path_ratio"] = raw_.raysPerSecond() > 0 ? path_.raysPerSecond() / raw_.raysPerSecond() : 0.0;
    o["raw_s"] = raw_.seconds;
    o["whitted_s"] = whitted_.seconds;
    o["path_s"] = path_.seconds;
    o["whitted_rays"] = whitted_.rays;
    o["path_rays"] = path_.rays;
    o["peak_memory_bytes"] = peakMemoryBytes();  // the process's peak RSS (per method: methods)
  }

 private:
  const BenchOptions& options_;
  const int spp_;
  RenderOptions render_;
  int threads_ = 0;
  Measured raw_, whitted_, path_;
  size_t triangles_ = 0;
  double bvh_ = 0;
};

}  // namespace

std::vector<float> parseDicingRates(const std::string& text) {
  std::vector<float> rates;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item.empty()) continue;
    char* end = nullptr;
    const float rate = std::strtof(item.c_str(), &end);
    if (!end || *end || !(rate > 0) || !std::isfinite(rate))
      throw InputError("--dicing-rates: '" + item + "' is not a positive number");
    rates.push_back(rate);
  }
  return rates;
}

BenchResult runBenchmark(const BenchOptions& options) {
  const std::vector<float> dicingRates = parseDicingRates(options.dicingRates);
  Bench bench(options);
  BenchResult result;
  result.threads = bench.threads();
  nlohmann::json& out = result.report;
  bench.measureWhitted(&out);
  bench.measurePath(&out);
  const std::string integrator =
      options.scene.integrator.empty() ? std::string("path") : options.scene.integrator;
  if (bench.load(integrator, std::nullopt).hasRelief()) {
    bench.measureReliefMethods(integrator, &out);
    bench.measureDicingRates(integrator, dicingRates, &out);
  }
  bench.addTotals(&out);
  return result;
}

std::string benchTable(const BenchResult& result) {
  const nlohmann::json& out = result.report;
  std::string s;
  appendf(&s, "scene %s, %dx%d, %d spp, %zu triangles (BVH %.3f s)\n",
          out["scene"].get<std::string>().c_str(), out["width"].get<int>(),
          out["height"].get<int>(), out["spp"].get<int>(), out["triangles"].get<size_t>(),
          out["bvh_s"].get<double>());
  appendf(&s, "  %-28s %10.2f Mrays/s\n", "raw Embree (camera rays)",
          out["raw_rays_per_s"].get<double>() / 1e6);
  appendf(&s, "  %-28s %10.2f Mrays/s   ratio %.2f   Embree share %.2f\n", "whitted (all rays)",
          out["whitted_rays_per_s"].get<double>() / 1e6, out["whitted_ratio"].get<double>(),
          out["whitted_embree_share"].get<double>());
  appendf(&s, "  %-28s %10.2f Mrays/s   ratio %.2f   Embree share %.2f\n", "path (all rays)",
          out["path_rays_per_s"].get<double>() / 1e6, out["path_ratio"].get<double>(),
          out["path_embree_share"].get<double>());
  if (out.contains("methods"))
    for (auto it = out["methods"].begin(); it != out["methods"].end(); ++it) {
      const nlohmann::json& m = it.value();
      const std::string speedup = m.contains("speedup")
                                      ? "   speed-up " + formatFixed(m["speedup"].get<double>()) +
                                            "x on " + std::to_string(result.threads) + " threads"
                                      : "";
      appendf(&s, "  relief %-21s %10.3f s        cost %.2fx none   Embree share %.2f%s\n",
              it.key().c_str(), m["render_s"].get<double>(), m["relative_cost"].get<double>(),
              m["embree_share"].get<double>(), speedup.c_str());
    }
  if (out.contains("dicing"))
    for (const auto& d : out["dicing"])
      appendf(&s, "  dicing rate %-6g %10zu triangles  dicing %.3f s  BVH %.3f s  %.1f MB\n",
              d["dicing_rate"].get<double>(), d["triangles"].get<size_t>(),
              d["dicing_s"].get<double>(), d["bvh_s"].get<double>(),
              d["scene_bytes"].get<double>() / 1e6);
  return s;
}

}  // namespace relief

// `relief bench SCENE`: raw Embree camera-ray throughput against the integrators' rays/s,
// measured in one run on the same scene, resolution and samples.
#include <tbb/task_arena.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/commands.h"
#include "core/error.h"
#include "render/renderer.h"

namespace relief::cli {

namespace {

struct BenchCommand {
  SceneOptions scene;
  bool json = false;
  bool noSpeedup = false;
  int repeats = 2;
  std::string dicingRates = "0.5,1,2,4";  // displacement set-up cost per rate ("" = none)
};

std::string formatFixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

struct Measured {
  double seconds = 0;
  uint64_t rays = 0;
  double raysPerSecond() const { return seconds > 0 ? double(rays) / seconds : 0; }
};

int runBench(const BenchCommand& cmd) {
  std::vector<float> dicingRates;  // checked before any work is done
  {
    std::stringstream rates(cmd.dicingRates);
    std::string item;
    while (std::getline(rates, item, ',')) {
      if (item.empty()) continue;
      char* end = nullptr;
      const float rate = std::strtof(item.c_str(), &end);
      if (!end || *end || !(rate > 0) || !std::isfinite(rate))
        throw InputError("--dicing-rates: '" + item + "' is not a positive number");
      dicingRates.push_back(rate);
    }
  }
  SceneOptions opts = cmd.scene;
  const int spp = opts.sppGiven() ? opts.spp : 4;
  RenderOptions ro;
  ro.threads = opts.threads;
  ro.quiet = true;

  // The fastest of a few repeats: the figure least disturbed by a shared machine.
  auto best = [&](auto&& once) {
    Measured m;
    for (int r = 0; r < std::max(1, cmd.repeats); ++r) {
      Measured x = once();
      if (m.seconds == 0 || x.seconds < m.seconds) m = x;
    }
    return m;
  };

  nlohmann::json out;
  Measured raw, whitted, path;
  size_t triangles = 0;
  double bvh = 0;
  const std::string scenePath = opts.scene.empty() ? defaultScenePath() : opts.scene;
  // The scene as the command line asks, with one integrator and relief method.
  auto loadWith = [&](const std::string& integrator, std::optional<ReliefMethod> relief) {
    SceneOverrides ov = opts.overrides();
    ov.spp = spp;
    ov.integrator = integrator;
    if (relief) ov.relief = relief;
    return loadScene(scenePath, ov);
  };
  auto timeRender = [&](Renderer& renderer) {
    return best([&] {
      RenderStats s;
      renderer.render(&s);
      return Measured{s.renderSeconds, s.rays.total()};
    });
  };
  // Embree's share of a render: the rays one pass cast, recorded, then traced again through
  // Embree alone (fastest of the repeats), over that pass's render time (the fastest).
  auto embreeShare = [&](Renderer& renderer, const Measured& rendered) {
    RayRecording recording;
    renderer.setRayRecording(&recording);
    renderer.render(nullptr);
    renderer.setRayRecording(nullptr);
    double replay = 0;
    for (int r = 0; r < std::max(1, cmd.repeats); ++r) {
      const double s = renderer.replaySeconds(recording);
      if (replay == 0 || s < replay) replay = s;
    }
    return rendered.seconds > 0 ? replay / rendered.seconds : 0.0;
  };
  // Set-up (dicing, BVH) plus render on one thread over the same on the bench's threads.
  const int threads = ro.threads > 0 ? ro.threads : tbb::this_task_arena::max_concurrency();
  auto speedup = [&](const Scene& scene, double setupSeconds, const Measured& rendered) {
    if (threads < 2 || cmd.noSpeedup) return 0.0;
    RenderOptions one = ro;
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
  };
  {
    Scene scene = loadWith("whitted", std::nullopt);
    Renderer renderer(scene, ro);
    triangles = renderer.geometry().triangleCount();
    bvh = renderer.bvhSeconds();
    raw = best([&] {
      Measured m;
      m.seconds = renderer.rawCameraRays(spp, &m.rays);
      return m;
    });
    whitted = timeRender(renderer);
    out["whitted_embree_share"] = embreeShare(renderer, whitted);
    out["scene"] = scene.path;
    out["width"] = scene.render.width;
    out["height"] = scene.render.height;
  }
  {
    Scene scene = loadWith("path", std::nullopt);
    Renderer renderer(scene, ro);
    path = timeRender(renderer);
    out["path_embree_share"] = embreeShare(renderer, path);
  }
  // Relief methods on the same scene: cost relative to --relief none, measured in this run.
  {
    const std::string integrator = opts.integrator.empty() ? std::string("path") : opts.integrator;
    if (loadWith(integrator, std::nullopt).hasRelief()) {
      double noneSeconds = 0;
      for (const ReliefMethod relief : allReliefMethods()) {
        const std::string method = reliefMethodName(relief);
        Scene s = loadWith(integrator, relief);
        Renderer renderer(s, ro);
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
        out["methods"][method] = j;
      }
      // Displacement's set-up per dicing rate: dicing, BVH build, triangles and memory.
      out["dicing"] = nlohmann::json::array();
      for (const float rate : dicingRates) {
        SceneOverrides ov = opts.overrides();
        ov.spp = spp;
        ov.integrator = integrator;
        ov.relief = ReliefMethod::Displacement;
        ov.dicingRate = rate;
        Scene s = loadScene(scenePath, ov);
        Renderer renderer(s, ro);
        nlohmann::json d = {{"dicing_rate", rate},
                            {"dicing_s", renderer.dicingStats().seconds},
                            {"bvh_s", renderer.bvhSeconds()},
                            {"triangles", renderer.geometry().triangleCount()},
                            {"scene_bytes", renderer.sceneBytes()}};
        // Not rendered: texture_bytes counts what dicing itself read.
        d.update(memoryAndDicingKeys(renderer.memory(), renderer.dicingStats(), true));
        out["dicing"].push_back(d);
      }
    }
  }
  out["spp"] = spp;
  out["triangles"] = triangles;
  out["bvh_s"] = bvh;
  out["raw_rays_per_s"] = raw.raysPerSecond();
  out["whitted_rays_per_s"] = whitted.raysPerSecond();
  out["path_rays_per_s"] = path.raysPerSecond();
  out["whitted_ratio"] =
      raw.raysPerSecond() > 0 ? whitted.raysPerSecond() / raw.raysPerSecond() : 0.0;
  out["path_ratio"] = raw.raysPerSecond() > 0 ? path.raysPerSecond() / raw.raysPerSecond() : 0.0;
  out["raw_s"] = raw.seconds;
  out["whitted_s"] = whitted.seconds;
  out["path_s"] = path.seconds;
  out["whitted_rays"] = whitted.rays;
  out["path_rays"] = path.rays;
  out["peak_memory_bytes"] = peakMemoryBytes();  // the process's peak RSS (per method: methods)
  if (cmd.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("scene %s, %dx%d, %d spp, %zu triangles (BVH %.3f s)\n",
                out["scene"].get<std::string>().c_str(), out["width"].get<int>(),
                out["height"].get<int>(), spp, triangles, bvh);
    std::printf("  %-28s %10.2f Mrays/s\n", "raw Embree (camera rays)", raw.raysPerSecond() / 1e6);
    std::printf("  %-28s %10.2f Mrays/s   ratio %.2f   Embree share %.2f\n",
                "whitted (all rays)", whitted.raysPerSecond() / 1e6,
                out["whitted_ratio"].get<double>(), out["whitted_embree_share"].get<double>());
    std::printf("  %-28s %10.2f Mrays/s   ratio %.2f   Embree share %.2f\n", "path (all rays)",
                path.raysPerSecond() / 1e6, out["path_ratio"].get<double>(),
                out["path_embree_share"].get<double>());
    if (out.contains("methods"))
      for (auto it = out["methods"].begin(); it != out["methods"].end(); ++it)
        std::printf("  relief %-21s %10.3f s        cost %.2fx none   Embree share %.2f%s\n",
                    it.key().c_str(), it.value()["render_s"].get<double>(),
                    it.value()["relative_cost"].get<double>(),
                    it.value()["embree_share"].get<double>(),
                    it.value().contains("speedup")
                        ? ("   speed-up " + formatFixed(it.value()["speedup"].get<double>()) +
                           "x on " + std::to_string(threads) + " threads")
                              .c_str()
                        : "");
    if (out.contains("dicing"))
      for (const auto& d : out["dicing"])
        std::printf("  dicing rate %-6g %10zu triangles  dicing %.3f s  BVH %.3f s  %.1f MB\n",
                    d["dicing_rate"].get<double>(), d["triangles"].get<size_t>(),
                    d["dicing_s"].get<double>(), d["bvh_s"].get<double>(),
                    d["scene_bytes"].get<double>() / 1e6);
  }
  return 0;
}

}  // namespace

Command addBench(CLI::App& app) {
  auto cmd = std::make_shared<BenchCommand>();
  CLI::App* sub =
      app.add_subcommand("bench", "throughput of raw Embree and of each integrator, in one run");
  cmd->scene.add(*sub, false);
  sub->add_flag("--json", cmd->json, "print JSON for scripts");
  sub->add_option("--repeats", cmd->repeats, "take the fastest of N runs");
  sub->add_flag("--no-speedup", cmd->noSpeedup,
                "skip the one-thread renders behind each method's \"speedup\"");
  sub->add_option("--dicing-rates", cmd->dicingRates,
                  "displacement set-up per dicing rate, comma-separated (\"\" = skip)");
  return [cmd] { return runBench(*cmd); };
}

}  // namespace relief::cli

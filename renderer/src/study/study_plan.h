// A study: one scene (or several), a reference configuration, and axes to sweep. This file turns a
// study file into the list of runs (each a scene variant plus render settings) that `relief study`
// renders; study/runner.h renders them, scores them and writes the results.
//
// Study file (JSON), documented in scenes/studies/README.md:
//   {"name": "...", "scene": "../flagship.json",            (relative to the study file)
//    "render":    {"res": "240x160", "spp": 16, "integrator": "path", "seed": 0, "max_depth": 5,
//                  "dicing_rate": 1},                        (defaults for every run)
//    "reference": {"method": "displacement", "dicing_rate": 0.5, "spp": 256},
//    "axes":      {"scene": [...], "method": [...], "spp": [...], "dicing_rate": [...],
//                  "step": [...], "fix": [...],
//                  "amplitude": [...], "elevation_deg": [...], "frequency": [...],
//                  "resolution": ["240x160", ...]},          (every combination is one run)
//    "fixes":     {"flip": {"relief": {"bump": {...}}, "render": {...}, "methods": ["bump"]}},
//    "runs":      [{"method": "bump", "spp": 64}, ...],      (or: these runs only, over the axes)
//    "quick":     {"render": ..., "reference": ..., "axes": ...}}  (merged over with --quick)
//
// Scene axes change the scene, so each of their combinations has its own reference render:
//   amplitude      multiplies every relief "scale" in the scene,
//   frequency      multiplies every height field's frequency (an image's "uv_scale"),
//   elevation_deg  moves the camera on its vertical circle about look_at, keeping distance and
//                  azimuth: 90 looks straight down, 0 is level (grazing on a floor),
//   resolution     sets the image size ("WxH").
//   scene          another scene file (relative to the study file): its own references.
// Method axes (method, spp, dicing_rate, step, fix) only change how the scene is rendered. A
// fix is a named patch (a failure-mode remedy switched on, say) merged into every relief
// object and into "render"; with "methods" it applies to those methods only. A
// dicing rate applies to displacement only and a finite-difference step to bump only, so the
// other methods' runs drop them (and duplicates are merged).
#pragma once
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace relief {

struct StudyPlan;

struct StudyRun {
  int scene = 0;            // index into StudyPlan::scenes
  bool sceneSwept = false;  // named in the key and the CSV's scene column
  std::string method;
  int spp = 0;
  std::optional<float> dicingRate, step;                    // method axes
  std::optional<std::string> fix;                           // method axis: a StudyPlan::fixes name
  std::optional<float> amplitude, elevationDeg, frequency;  // scene axes
  std::optional<std::string> resolution;                    // scene axis, "WxH"
  // Filename-safe ids: the run, and the scene variant (which the reference shares).
  std::string key(const StudyPlan& plan) const;
  std::string sceneKey(const StudyPlan& plan) const;
  // What a run's one-off costs (a normal map's bake, a texture's MIP levels) depend on: its
  // method, fix and scene variant, not its spp. `relief study` pays them in an untimed
  // warm-up render once per value.
  std::string warmUpKey(const StudyPlan& plan) const;
};

struct StudyReference {
  std::string method = "displacement";
  int spp = 256;
  float dicingRate = 0.5f;
};

struct StudyScene {
  std::string name;      // the file's stem: names the runs
  std::string path;      // resolved
  nlohmann::json scene;  // the file as read
  int spp = 16;          // its render.spp (the runs' default unless the study sets one)
};

struct StudyPlan {
  std::string name;       // for titles
  std::string studyPath;  // the study file
  std::vector<StudyScene> scenes;
  nlohmann::json fixes = nlohmann::json::object();  // name → {"relief", "render", "methods"}
  SceneOverrides render;  // the study's "render" defaults (width, height, spp, ...)
  StudyReference reference;
  std::vector<std::string> sweptAxes;  // axes with values, in the order listed above
  std::vector<StudyRun> runs;          // grouped by sceneKey(), in first-seen order
  bool quick = false;

  // What must match for results in an output folder to be reused (scenes, fixes, settings,
  // reference).
  nlohmann::json fingerprint() const;
};

// Reads a study file; throws InputError naming the file and the problem.
StudyPlan loadStudy(const std::string& path, bool quick);

// The scene JSON for one run's scene axes (amplitude, frequency, elevation) and, for bump, its
// finite-difference step. `where` names the scene in messages.
nlohmann::json sceneVariant(const nlohmann::json& scene, const StudyRun& run,
                            const std::string& where);

// "WxH" → (w, h); throws InputError naming `where`.
std::pair<int, int> parseResolution(const std::string& text, const std::string& where);

// The scene JSON a run renders: its scene's variant and, unless for the reference, its fix
// (merged into every relief object and into "render").
nlohmann::json runScene(const StudyPlan& plan, const StudyRun& run, bool forReference);

// The overrides a run renders with: the study's defaults, then the run's own settings.
SceneOverrides runOverrides(const StudyPlan& plan, const StudyRun& run);
// The reference's overrides for the scene variant of `run`.
SceneOverrides referenceOverrides(const StudyPlan& plan, const StudyRun& run);

}  // namespace relief

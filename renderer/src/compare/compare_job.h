// `relief compare`: the same scene once per relief method — same camera, lights, spp and seed
// — each measured against the displacement render, written as one EXR and PNG per method,
// compare.json, the still compare.png, the interactive page compare.html (compare_page.h) and
// compare.exr with every method as a layer (layered_exr.h). A scene with a "compare" block renders
// its variants instead (different models, e.g. the bake round trip), each measured against the
// variant it names as the reference:
//   "compare": {"reference": "high poly",
//               "variants": [{"name": "high poly", "objects": [...]}, ...]}
// Each variant is the scene with its own objects added to the shared "objects" (which may be
// absent).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "scene/scene_request.h"

namespace relief {

struct CompareJobOptions {
  SceneRequest scene;  // scene.scene: the scene file (required); each method sets its relief
  std::string outDir;
  std::string methods = "none,bump,normal,parallax,pom,hybrid,auto,displacement";
  bool methodsGiven = false;  // --methods on the command line (refused for variants)
  // compare.html is not written when it would be larger than this (--page-budget): a browser
  // cannot parse a page of several hundred MB (V8's longest string is ~0.5 G characters).
  size_t pageBudgetBytes = size_t(256) << 20;
};

// What to render: a name and how to load its scene.
struct CompareRun {
  std::string name;
  std::function<Scene()> load;
};

struct ComparePlan {
  std::vector<CompareRun> runs;  // the reference first
  std::string referenceName = "displacement";
  bool variants = false;  // from the scene's "compare" block (else one run per method)
};

// The runs, checked before anything is rendered: --methods (displacement always included, and
// first) or the scene's variants (names unique as files, the reference among them).
ComparePlan planComparison(const CompareJobOptions& options);

// File names for a run: "low + baked map" → "low-baked-map".
std::string compareFileStem(const std::string& name);

// Plans, creates outDir, renders every run (one line each on stderr unless quiet), measures
// them against the reference and writes the files. Throws InputError for bad input (a scene
// without relief in method mode, an output over an input, an uncreatable folder).
// Returns the names of the files it wrote beside the renders, in order (compare.json,
// compare.png, compare.exr, and compare.html unless it was over the page budget).
std::vector<std::string> compareToFolder(const CompareJobOptions& options);

}  // namespace relief

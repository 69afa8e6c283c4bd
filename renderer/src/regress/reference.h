// Rendering a regression case, and the references it is checked against.
//
// A reference is K replicas of the case (its scene and settings, at its own spp) rendered with
// the seeds kReferenceSeedBase + k, combined per pixel into the mean and the variance of that
// mean (the spread between replicas / K: the true variance of a randomised-QMC estimate, which
// the film's per-sample variance is not). Three files per case in the references folder:
//   <case>.mean.exr   R G B A, half float, zip
//   <case>.var.exr    variance.R/G/B/A of the mean, half float, zip
//   <case>.json       what it was made from: settings, replicas, seeds, scene hash, relief
//                     version, date, image mean, noise figure, and times: build_s (the
//                     Renderer's set-up), render_s (the median replica; the first render after
//                     a load, with cold caches, is first_render_s) and timed_s = build_s +
//                     render_s, what the performance flag compares a run's set-up + render with
// `relief regress --update` writes all three to temporary files first and renames them into
// place, so an interrupted update leaves the old reference intact.
#pragma once
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/clock.h"  // utcNow, for records and reports
#include "regress/statistics.h"
#include "regress/suite.h"
#include "render/renderer.h"

namespace relief::regress {

struct CaseRender {
  Image image;
  double loadSeconds = 0;    // parsing the scene, plugins, textures (not timed for perf)
  double buildSeconds = 0;   // geometry, dicing and BVH: the Renderer's set-up
  double renderSeconds = 0;  // tracing
  RenderStats stats;
  double timedSeconds() const { return buildSeconds + renderSeconds; }
};

// Renders the case at `seed` through the C++ API. Scene loading and set-up are serialised
// across threads (so --jobs can render cases side by side safely); tracing is not.
CaseRender renderCase(const RegressionCase& c, uint32_t seed, const RenderOptions& options);

struct ReferenceSet {
  Reference data;
  nlohmann::json info;
};

// Renders the K replicas of a case. `onReplica(k)` is called after each.
ReferenceSet renderReference(const RegressionCase& c, const RenderOptions& options,
                             const std::function<void(int)>& onReplica = {});

struct ReferencePaths {
  std::string mean, variance, info;
};
ReferencePaths referencePaths(const std::string& dir, const std::string& caseName);

// Reads a stored reference; nullopt when none of its files exist. Throws InputError when it is
// incomplete or unreadable (naming the file).
std::optional<ReferenceSet> loadReference(const std::string& dir, const std::string& caseName);

// Writes the three files (temporary names, then renamed). Throws InputError.
void writeReference(const std::string& dir, const std::string& caseName, const ReferenceSet& ref);

// Why a stored reference cannot be used for a case (its settings differ), or empty.
std::string referenceMismatch(const RegressionCase& c, const ReferenceSet& ref);

// One line saying how a new reference differs from the old one, for --update: the image mean
// per channel, its change, and whether that change is beyond the two references' noise.
std::string describeReferenceChange(const ReferenceSet& before, const ReferenceSet& after);

}  // namespace relief::regress

// One `relief render`: the scene loaded, rendered (whole or a part for relief merge) and
// written, with optional --stats JSON. An interrupted render keeps what it finished as a
// partial image, without ever replacing a complete one.
#pragma once
#include <string>

#include "render/film.h"
#include "render/part_metadata.h"
#include "scene/scene_request.h"

namespace relief {

struct RenderJobOptions {
  SceneRequest scene;
  std::string output;     // .exr, .png or .jpg
  std::string statsPath;  // "" = no --stats
  // A part: a crop "X0,Y0,X1,Y1", a band of rows, and/or sample indices "A:B" ("" = all).
  std::string crop, samples;
  std::string tile;                  // the band as given ("I/N"), for messages
  int bandIndex = 0, bandCount = 0;  // band I of N equal bands of rows; N = 0: no band
  bool half = false;                 // EXR: half-float channels
  bool part() const { return !crop.empty() || !tile.empty() || bandCount > 0 || !samples.empty(); }
};

struct RenderJobResult {
  enum class Outcome {
    Complete,         // the image is written
    Partial,          // interrupted: the tiles done are written (marked relief:partial)
    NothingRendered,  // interrupted before any pixel: nothing written
  };
  Outcome outcome = Outcome::Complete;
  std::string written;  // the image file: the output, or NAME.partial.EXT beside it
  PixelRect crop;       // what was rendered
  SampleRange samples;
  int width = 0, height = 0, spp = 0;  // the scene's
  double renderSeconds = 0;
};

// Checks the output and the part before loading the scene, refuses outputs over the files the
// scene reads, renders on options.scene.threads cores (a stop request in sampling keeps the
// tiles done; in set-up it throws Interrupted) and writes the image and the stats. Throws
// InputError for bad input, WriteError when a file cannot be written.
RenderJobResult renderToFile(const RenderJobOptions& options);

// NAME.partial.EXT beside NAME.EXT: where an interrupted render goes when NAME.EXT holds an
// image it must not replace.
std::string partialPathFor(const std::string& output);

// Whether the interrupted render `partial` may replace `output`: nothing is there, or a
// partial image of the same render (relief:partial, the same fingerprint, crop and samples).
// A complete image, another render's partial or an unreadable file is kept.
bool partialMayReplace(const std::string& output, const Image& partial);

}  // namespace relief

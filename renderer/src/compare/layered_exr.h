// One multi-layer EXR holding several renders of one frame: each image's channels under its
// layer name ("bump.R", "bump.G", "bump.B", "bump.A", ...), the OpenEXR naming that tev, nuke
// and OpenImageIO's own tools browse by prefix. `relief compare` writes every method into
// compare.exr this way, so the methods can be flipped between in one viewer window.
#pragma once
#include <string>
#include <vector>

#include "image/image.h"

namespace relief {

struct ExrLayer {
  std::string name;              // the channel prefix, without the dot
  const Image* image = nullptr;  // all its channels are written, as 32-bit float
};

// Writes the layers in order, each image's channels in its own order, through
// writeEncodedImage (atomically, zip-compressed, the first image's crop window as the data
// window like writeImage). Throws std::invalid_argument when there is no layer, a name is empty
// or holds a '.', two names repeat, or the images differ in size or window.
void writeLayeredExr(const std::vector<ExrLayer>& layers, const std::string& path);

}  // namespace relief

// `relief normalmap HEIGHT -o NORMAL.png`: the slides' section I, literally.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/stop.h"
#include "textures/normalmap_from_height.h"

namespace relief::cli {

namespace {

struct NormalmapCommand {
  std::string height, output;
  float scale = 1;
  int bits = 8;
  std::string border = "wrap";
};

// The height image as floats. Scanline files are read in bands of rows with a stop poll
// between them: a big one takes seconds, and Ctrl-C should not wait for it.
OIIO::ImageBuf readHeight(const std::string& path) {
  auto input = OIIO::ImageInput::open(path);
  if (input && input->spec().tile_width == 0 && input->spec().deep == false) {
    const OIIO::ImageSpec spec = input->spec();
    OIIO::ImageSpec floats = spec;
    floats.set_format(OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf height(floats);
    constexpr int kBand = 64;
    for (int y = spec.y; y < spec.y + spec.height; y += kBand) {
      throwIfStopRequested("reading the height image");
      const int end = std::min(spec.y + spec.height, y + kBand);
      if (!input->read_scanlines(0, 0, y, end, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                                 height.pixeladdr(spec.x, y)))
        throw InputError(path + ": cannot read height image: " + input->geterror());
    }
    return height;
  }
  OIIO::ImageBuf height(path);  // tiled or unreadable: OIIO's own read (and message)
  if (!height.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw InputError(path + ": cannot read height image: " + height.geterror());
  return height;
}

int runNormalmap(const NormalmapCommand& cmd) {
  refuseOutputOverInput(cmd.output, {cmd.height}, "-o");
  const OIIO::ImageBuf height = readHeight(cmd.height);
  if (!std::isfinite(cmd.scale)) throw InputError("--scale must be finite");
  const OIIO::ImageBuf normals = normalMapFromHeight(height, cmd.scale, cmd.border == "wrap");
  writeNormalMap(normals, cmd.output, cmd.bits);
  return 0;
}

}  // namespace

Command addNormalmap(CLI::App& app) {
  auto cmd = std::make_shared<NormalmapCommand>();
  CLI::App* sub =
      app.add_subcommand("normalmap", "build a tangent-space normal map from a height map");
  sub->add_option("height", cmd->height, "height image (values in [0,1])")->required();
  sub->add_option("-o,--output", cmd->output, "normal map (.png 8/16-bit, .exr)")->required();
  sub->add_option("--scale", cmd->scale, "a: S = (1, 0, a·(H(i+1,j) − H(i−1,j)))");
  sub->add_option("--bits", cmd->bits, "8 or 16 (PNG)")->check(CLI::IsMember({8, 16}));
  sub->add_option("--border", cmd->border, "wrap or clamp")
      ->check(CLI::IsMember({"wrap", "clamp"}));
  return [cmd] { return runNormalmap(*cmd); };
}

}  // namespace relief::cli

// `relief normalmap HEIGHT -o NORMAL.png`: the slides' section I, literally.
#include <OpenImageIO/imagebuf.h>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "relief/normalmap_from_height.h"

namespace relief::cli {

namespace {

struct NormalmapCommand {
  std::string height, output;
  float scale = 1;
  int bits = 8;
  std::string border = "wrap";
};

int runNormalmap(const NormalmapCommand& cmd) {
  refuseOutputOverInput(cmd.output, {cmd.height}, "-o");
  OIIO::ImageBuf height(cmd.height);
  if (!height.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw InputError(cmd.height + ": cannot read height image: " + height.geterror());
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

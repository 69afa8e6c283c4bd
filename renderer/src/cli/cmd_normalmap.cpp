// `relief normalmap HEIGHT -o NORMAL.png`: a normal map built from a height map as the CS300
// course slides "Bump Mapping & Normal Mapping" build one (textures/normalmap_from_height.h).
#include "cli/commands.h"
#include "textures/normalmap_from_height.h"

namespace relief::cli {

namespace {

struct NormalmapCommand {
  std::string height, output;
  float scale = 1;
  int bits = 8;
  std::string border = "wrap";
};

int runNormalmap(const NormalmapCommand& cmd) {
  normalMapFileFromHeightFile(cmd.height, cmd.output, cmd.scale, cmd.bits, cmd.border == "wrap");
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

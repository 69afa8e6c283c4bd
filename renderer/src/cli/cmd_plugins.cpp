// `relief plugins`: what is on the plugin search path; `--doc NAME`: one plugin's parameter
// table and scene example, as the plugin exports them.
#include "cli/commands.h"
#include "plugins/plugin_doc.h"
#include "plugins/registry.h"

namespace relief::cli {

Command addPlugins(CLI::App& app) {
  auto* sub = app.add_subcommand("plugins", "list the material plugins found on the search path");
  auto doc = std::make_shared<std::string>();
  sub->add_option("--doc", *doc, "print the parameter table and a scene example of one plugin")
      ->type_name("NAME");
  return [doc] {
    auto& registry = PluginRegistry::instance();
    if (!doc->empty()) {
      // An unknown name throws InputError (exit 2), naming the folders searched.
      std::printf("%s", formatPluginDoc(registry.find(*doc)).c_str());
      return 0;
    }
    std::printf("search path:\n");
    for (const auto& d : registry.searchPath()) std::printf("  %s\n", d.c_str());
    std::printf("plugins (API version %d):\n", kPluginApiVersion);
    for (const auto& [name, summary] : registry.available())
      std::printf("  %-12s %s\n", name.c_str(), summary.c_str());
    return 0;
  };
}

}  // namespace relief::cli

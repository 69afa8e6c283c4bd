// A plugin's documentation as the plugin exports it (PluginInfo's parameter groups and scene
// example), for `relief plugins --doc NAME` and for the tests that hold the tables to what the
// plugins read.
#pragma once
#include <relief/plugin.h>

#include <string>
#include <vector>

namespace relief {

// Every parameter name in the plugin's table, its own group first, in table order.
std::vector<std::string> parameterNames(const PluginInfo& info);

// The name and summary, the parameter table (one Markdown table per group: name | type | default |
// meaning) and the scene example, as `relief plugins --doc` prints them.
std::string formatPluginDoc(const PluginInfo& info);

}  // namespace relief

#include "plugins/plugin_doc.h"

#include <sstream>

namespace relief {

namespace {

// A table cell: `|` would end the cell early, and a missing text shows as a dash.
std::string cell(const char* text) {
  if (!text || !*text) return "—";
  std::string out;
  for (const char* c = text; *c; ++c) out += *c == '|' ? std::string("\\|") : std::string(1, *c);
  return out;
}

void formatGroup(const ParamGroup& group, std::ostringstream& out) {
  out << "\n" << (group.title && *group.title ? group.title : "parameters") << ":\n\n";
  out << "| name | type | default | meaning |\n|---|---|---|---|\n";
  for (size_t i = 0; i < group.count; ++i) {
    const ParamDoc& p = group.params[i];
    out << "| `" << cell(p.name) << "` | " << cell(p.type) << " | " << cell(p.def) << " | "
        << cell(p.meaning) << " |\n";
  }
}

}  // namespace

std::vector<std::string> parameterNames(const PluginInfo& info) {
  std::vector<std::string> names;
  for (size_t g = 0; g < info.paramGroupCount; ++g)
    for (size_t i = 0; i < info.paramGroups[g].count; ++i)
      names.emplace_back(info.paramGroups[g].params[i].name);
  return names;
}

std::string formatPluginDoc(const PluginInfo& info) {
  std::ostringstream out;
  out << info.name << " — " << (info.summary ? info.summary : "") << "\n";
  if (info.paramGroupCount == 0) out << "\nparameters: none\n";
  for (size_t g = 0; g < info.paramGroupCount; ++g) formatGroup(info.paramGroups[g], out);
  if (info.example && *info.example) out << "\nscene example:\n\n" << info.example << "\n";
  return out.str();
}

}  // namespace relief

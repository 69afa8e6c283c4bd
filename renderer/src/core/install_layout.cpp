#include "core/install_layout.h"

#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;

namespace relief {

std::string executableDir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::vector<std::string> pluginDirsBesideExecutable() {
  const std::string exe = executableDir();
  if (exe.empty()) return {};
  return {exe + "/materials", exe + "/../lib/relief/materials"};
}

std::string findDataFile(const std::string& relative, std::vector<std::string>* tried) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("RELIEF_DATA_DIR"); env && *env)
    candidates.push_back(std::string(env) + "/" + relative);
  const std::string exe = executableDir();
  if (!exe.empty()) {
    candidates.push_back(exe + "/share/relief/" + relative);
    candidates.push_back(exe + "/../share/relief/" + relative);
  }
  if (tried) *tried = candidates;
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return fs::weakly_canonical(c, ec).string();
  }
  return "";
}

}  // namespace relief

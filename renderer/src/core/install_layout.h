// Where relief finds what it ships beside its binary. The build tree and an installed prefix
// have the same shape relative to the executable, so neither needs a path compiled in:
//   build tree:  build/relief   build/materials/*.so            build/share/relief/...
//   installed:   PREFIX/bin/relief   PREFIX/lib/relief/materials/*.so   PREFIX/share/relief/...
// (`cmake --install build --prefix PREFIX`; docs/architecture.md, "Installing").
#pragma once
#include <string>
#include <vector>

namespace relief {

// The running executable's folder ("" when /proc/self/exe cannot be read).
std::string executableDir();

// Plugin folders beside the executable: EXE/materials, then EXE/../lib/relief/materials.
std::vector<std::string> pluginDirsBesideExecutable();

// The shipped data file `relative` (e.g. "scripts/study_charts.py"): the first that exists of
// $RELIEF_DATA_DIR/relative, EXE/share/relief/relative, EXE/../share/relief/relative; "" when
// none does. `tried` (optional) gets every candidate, for the error message.
std::string findDataFile(const std::string& relative, std::vector<std::string>* tried = nullptr);

}  // namespace relief

// Writing outputs so that an existing file is never damaged: the bytes go to a temporary file
// beside the target, every write(), the fsync() and the close() are checked, and only a
// complete file is renamed over the target. On any failure the temporary file is removed and
// the old file stays as it was.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace relief {

// ".STEM.tmp-HOST-PID-RANDOM.EXT" in the target's folder: the extension stays last (image
// libraries pick the format from it), and processes on several machines writing into one
// shared folder never share a name.
std::string temporaryNameBeside(const std::string& path);

// The folder `path` would be written into ("." for a bare name); throws InputError
// "PATH: folder 'DIR' does not exist" when it is not a folder.
std::string requireOutputFolder(const std::string& path);

// Writes `bytes` to `path` as described above. Throws InputError when the folder does not
// exist or no file can be created in it (a bad output path, exit 2), WriteError when the
// bytes cannot all be written (disk full, quota, file-size limit, I/O error; exit 1).
void writeFileAtomically(const std::string& path, std::string_view bytes);

// True when the two paths name the same file: equal after resolving symlinks, "." and ".."
// (std::filesystem::weakly_canonical, so either may not exist yet), or hard links to one file.
bool samePath(const std::string& a, const std::string& b);

// Throws InputError naming the file when `output` is one of `inputs` (samePath): writing it
// would destroy an input of the command. `what` names the output, e.g. "-o".
void refuseOutputOverInput(const std::string& output, const std::vector<std::string>& inputs,
                           const std::string& what = "the output");

}  // namespace relief

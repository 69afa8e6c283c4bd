#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include "core/error.h"

namespace fs = std::filesystem;

namespace relief {

std::string temporaryNameBeside(const std::string& path) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  char host[64] = "";
  gethostname(host, sizeof host - 1);
  std::random_device random;
  return (dir / ("." + target.stem().string() + ".tmp-" + host + "-" + std::to_string(getpid()) +
                 "-" + std::to_string(random()) + target.extension().string()))
      .string();
}

std::string requireOutputFolder(const std::string& path) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(path + ": folder '" + dir.string() + "' does not exist");
  return dir.string();
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  const fs::path target(path), dir = requireOutputFolder(path);
  std::error_code ec;
  const std::string tmp = temporaryNameBeside(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    throw InputError(path + ": cannot create a file in '" + dir.string() +
                     "': " + std::strerror(errno));
  auto fail = [&](const std::string& what, int error, bool open) {
    if (open) ::close(fd);
    ::unlink(tmp.c_str());
    throw WriteError(path + ": cannot write (" + what + ": " + std::strerror(error) +
                     "); the existing file, if any, is unchanged");
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write", n < 0 ? errno : ENOSPC, true);
    done += size_t(n);
  }
  // Data on disk before the rename makes it visible: a crash leaves the old file or the new.
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) fail("fsync", errno, true);
  if (::close(fd) != 0) fail("close", errno, false);
  fs::rename(tmp, target, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    throw InputError(path + ": cannot replace the file: " + ec.message());
  }
}

bool samePath(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  if (!ea && !eb && ca == cb) return true;
  std::error_code ec;
  return fs::equivalent(a, b, ec);  // hard links; false (with ec) when either is missing
}

void refuseOutputOverInput(const std::string& output, const std::vector<std::string>& inputs,
                           const std::string& what) {
  for (const std::string& input : inputs)
    if (!input.empty() && samePath(output, input))
      throw InputError(output + ": " + what + " is also an input of this command" +
                       (input == output ? "" : " (" + input + ")") +
                       "; writing it would destroy that input: choose another output path");
}

}  // namespace relief

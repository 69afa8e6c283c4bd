#include "core/output_lock.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/clock.h"
#include "core/error.h"

namespace relief {

namespace fs = std::filesystem;

namespace {

std::string hostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown-host";
  return name;
}

// This process's command line, as ps shows it (arguments joined by spaces).
std::string commandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && text.back() == '\0') text.pop_back();
  for (char& c : text)
    if (c == '\0' || c == '\n') c = ' ';
  return text.size() > 400 ? text.substr(0, 400) + "..." : text;
}

struct Holder {
  long pid = 0;
  std::string host, started, command;
  bool valid() const { return pid > 0 && !host.empty(); }
  std::string describe() const {
    if (!valid()) return "a relief whose lock file names no owner";
    return "pid " + std::to_string(pid) + " on host " + host +
           (started.empty() ? "" : ", since " + started) + (command.empty() ? "" : ": " + command);
  }
};

Holder readHolder(int fd) {
  std::string text;
  char buf[1024];
  for (off_t at = 0;;) {
    const ssize_t n = pread(fd, buf, sizeof buf, at);
    if (n <= 0 || text.size() > 8192) break;
    text.append(buf, size_t(n));
    at += n;
  }
  Holder h;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const size_t space = line.find(' ');
    if (space == std::string::npos) continue;
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    if (key == "pid") h.pid = std::atol(value.c_str());
    if (key == "host") h.host = value;
    if (key == "started") h.started = value;
    if (key == "command") h.command = value;
  }
  return h;
}

bool alive(long pid) {
  return kill(pid_t(pid), 0) == 0 || errno == EPERM;
}

bool sameFile(int fd, const std::string& path) {
  struct stat a {
  }, b{};
  return fstat(fd, &a) == 0 && stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino;
}

}  // namespace

std::string lockFileBeside(const std::string& file) {
  const fs::path p(file);
  return (p.parent_path() / ("." + p.filename().string() + ".lock")).string();
}

OutputLock::OutputLock(const std::string& lockFile, const std::string& what,
                       IfUncreatable ifUncreatable)
    : path_(lockFile) {
  const std::string host = hostName();
  const std::string mine = lockFile + ".tmp-" + host + "-" + std::to_string(getpid());
  auto uncreatable = [&](const std::string& why) {
    if (ifUncreatable == IfUncreatable::Proceed) return;
    throw InputError(lockFile + ": cannot create the lock file for " + what + ": " + why);
  };
  // The complete file under a private name first: a prober never sees a half-written one.
  const int fd = ::open(mine.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    uncreatable(std::strerror(errno));
    return;
  }
  const std::string content = "pid " + std::to_string(getpid()) + "\nhost " + host + "\nstarted " +
                              utcNow() + "\ncommand " + commandLine() + "\n";
  if (::write(fd, content.data(), content.size()) != ssize_t(content.size())) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    ::unlink(mine.c_str());
    uncreatable(why);
    return;
  }
  ::flock(fd, LOCK_EX | LOCK_NB);  // best effort: some network file systems have no flock
  auto fail = [&](const std::string& message) {
    ::close(fd);
    ::unlink(mine.c_str());
    throw InputError(message);
  };
  for (int attempt = 0; attempt < 50; ++attempt) {
    if (::link(mine.c_str(), lockFile.c_str()) == 0) {
      ::unlink(mine.c_str());
      fd_ = fd;
      return;
    }
    const int linkError = errno;
    struct stat st {};
    if (fstat(fd, &st) == 0 && st.st_nlink == 2) {  // NFS: the link happened, the reply was lost
      ::unlink(mine.c_str());
      fd_ = fd;
      return;
    }
    if (linkError != EEXIST) {
      ::close(fd);
      ::unlink(mine.c_str());
      uncreatable(std::strerror(linkError));
      return;
    }
    // Someone's lock is there: a live run, or one that died without removing it.
    const int theirs = ::open(lockFile.c_str(), O_RDWR | O_CLOEXEC);
    if (theirs < 0) continue;  // removed meanwhile: try again
    const bool locked = ::flock(theirs, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
    const Holder holder = readHolder(theirs);
    const bool sameHost = holder.host == host;
    if (locked) {
      ::close(theirs);
      // A dead owner's file, flocked by another run taking it over: see who wins.
      if (sameHost && holder.valid() && !alive(holder.pid)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      fail(what + " is in use by another relief (" + holder.describe() +
           "); wait for it to end, or stop it");
    }
    if (!sameFile(theirs, lockFile)) {  // replaced while we opened it: look again
      ::close(theirs);
      continue;
    }
    if (!holder.valid() || !sameHost) {
      ::close(theirs);
      fail(what + " is locked by " + holder.describe() +
           (holder.valid() ? "; its process cannot be checked from host " + host : "") +
           ". If no relief is writing it any more, remove " + lockFile);
    }
    if (alive(holder.pid)) {
      ::close(theirs);
      fail(what + " is in use by another relief (" + holder.describe() +
           "); wait for it to end, or stop it");
    }
    // Stale: removed while we hold its flock, so no other run taking it over removes ours.
    warnOnce(lockFile + ": taking over the lock of pid " + std::to_string(holder.pid) + " on " +
             host + ", which is no longer running");
    ::unlink(lockFile.c_str());
    ::close(theirs);
  }
  fail(lockFile + ": cannot take the lock for " + what + " (it keeps changing)");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  if (sameFile(fd_, path_)) ::unlink(path_.c_str());
  ::close(fd_);
}

}  // namespace relief

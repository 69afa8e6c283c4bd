// A lock on an output (a study or regress folder, a rendered file), so two runs never write
// the same files at once.
//
// The lock is a file holding its owner's pid, host, start time and command. It is made
// under a private name and hard-linked into place (atomic, and safe on NFS, where O_EXCL once
// was not), and its owner holds flock(2) on it for the whole run: the kernel drops that lock
// when the owner dies however it dies, so a local prober tells a live owner from a dead one
// even if the pid has been reused. The file is removed on every exit that unwinds (normal
// end, error, Ctrl-C); after a kill (SIGKILL, a second Ctrl-C) it stays, and the next run on
// the same host takes it over with a warning once its pid is gone. A lock from another host
// is never taken over (its pid cannot be checked from here): the message says which file to
// remove.
#pragma once
#include <string>

namespace relief {

class OutputLock {
 public:
  enum class IfUncreatable { Throw, Proceed };
  // Takes `lockFile`, which guards `what` (named in messages). A lock held by a live run, or
  // by any run on another host, throws InputError naming its pid and host. When the file
  // cannot be made at all (no such folder, read-only), IfUncreatable::Proceed goes on
  // unlocked, leaving the error to the writer that follows.
  OutputLock(const std::string& lockFile, const std::string& what,
             IfUncreatable ifUncreatable = IfUncreatable::Throw);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  std::string path_;
  int fd_ = -1;
};

// The lock file of a rendered file: ".NAME.lock" beside it.
std::string lockFileBeside(const std::string& file);

}  // namespace relief

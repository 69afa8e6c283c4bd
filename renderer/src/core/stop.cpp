#include "core/stop.h"

#include <signal.h>

namespace relief {

namespace {

std::atomic<bool> gStop{false};

extern "C" void onStopSignal(int sig) {
  if (gStop.exchange(true)) {
    // The second signal: the user does not want to wait for the tiles in flight.
    signal(sig, SIG_DFL);
    raise(sig);
  }
}

}  // namespace

void installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // reads and writes in flight carry on
  // A SIGINT ignored by the parent (a background job of a non-interactive shell) stays so.
  struct sigaction previous {};
  if (sigaction(SIGINT, nullptr, &previous) == 0 && previous.sa_handler != SIG_IGN)
    sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

const std::atomic<bool>& stopFlag() {
  return gStop;
}

void throwIfStopRequested(const char* phase) {
  if (stopRequested()) throw Interrupted(std::string("while ") + phase);
}

void requestStop() {
  gStop.store(true);
}

void clearStopRequest() {
  gStop.store(false);
}

}  // namespace relief

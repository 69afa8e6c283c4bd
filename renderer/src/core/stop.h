// The process-wide stop flag: SIGINT and SIGTERM set it, every long phase polls it.
//
// main installs the handlers before any command runs. The first signal only asks for a stop:
// sampling finishes the tiles in flight (relief render writes them as a partial image), and
// every set-up phase (dicing, normal-map baking, Embree's BVH build, texture MIP levels, the
// loops of study and regress between runs) throws Interrupted at its next poll, which main
// maps to exit 130. A second signal kills the process at once (the default action).
#pragma once
#include <atomic>
#include <stdexcept>
#include <string>

namespace relief {

// A phase stopped because a stop was requested; not an error in the input or the program.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& phase) : std::runtime_error("interrupted " + phase) {}
};

// SIGINT and SIGTERM set the flag (the second one kills). Idempotent.
void installStopHandlers();
// The flag itself, for code that stops on its own terms (RenderOptions::cancel).
const std::atomic<bool>& stopFlag();
inline bool stopRequested() {
  return stopFlag().load(std::memory_order_relaxed);
}
// Throws Interrupted("while " + phase) when a stop was requested.
void throwIfStopRequested(const char* phase);
// For tests: set or clear the flag as a signal would.
void requestStop();
void clearStopRequest();

}  // namespace relief

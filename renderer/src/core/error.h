// Errors that cross module boundaries. InputError = the user's input is wrong (exit 2);
// WriteError = an output could not be written (exit 1); anything else escaping main is an
// internal failure (exit 1).
#pragma once
#include <stdexcept>
#include <string>

namespace relief {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An output could not be written completely (disk full, quota, I/O error): exit 1, with the
// message, and the existing file left as it was.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Warnings go to stderr once per distinct message (thread-safe).
void warnOnce(const std::string& message);

}  // namespace relief

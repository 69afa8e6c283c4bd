// Shared by the libFuzzer targets in this folder (see CMakeLists.txt): where a target writes
// its input so relief's loaders, which read files, can read it, and what counts as a finding.
//
// A loader given any bytes must either succeed or throw InputError (exit 2: bad input). A crash,
// a sanitizer report, a hang, or any other exception (exit 1: an internal failure for what is
// only bad input) is a finding: the target aborts so libFuzzer saves the input.
#pragma once
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <new>
#include <string>

#include "core/error.h"

namespace relief::fuzz {

// RELIEF_FUZZ_WORK/<folder>/.fuzz-<pid><extension>: the folders mirror the source tree's
// scenes/ and tests/regression/ (their files linked), so relative names in an input resolve as
// they would beside the shipped files.
inline std::string scratchFile(const std::string& folder, const std::string& extension) {
  const char* work = std::getenv("RELIEF_FUZZ_WORK");
  const std::string root = work ? work : RELIEF_FUZZ_WORK_DEFAULT;
  return root + "/" + folder + "/.fuzz-" + std::to_string(::getpid()) + extension;
}

inline std::string writeScratch(const std::string& folder, const std::string& extension,
                                const uint8_t* data, size_t size) {
  const std::string path = scratchFile(folder, extension);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

// Runs `load`; InputError is the expected answer to bad bytes, anything else aborts.
template <class F>
void expectSuccessOrInputError(F&& load) {
  try {
    load();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: not an InputError: %s\n", e.what());
    std::abort();
  }
}

}  // namespace relief::fuzz

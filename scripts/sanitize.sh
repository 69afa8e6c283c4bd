#!/usr/bin/env bash
# The checked build: the whole test suite built with clang under AddressSanitizer and
# UndefinedBehaviorSanitizer (asserts on), plus the libFuzzer targets of tests/fuzz run for
# RELIEF_FUZZ_SECONDS each (default 30). Any sanitizer report, crash or fuzz finding fails it.
#   bash scripts/sanitize.sh [BUILD_DIR]     (default build-sanitize; run after install-deps.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-sanitize}
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE= -DCMAKE_CXX_FLAGS="-O2 -g1" \
  -DCMAKE_CXX_COMPILER=clang++ -DRELIEF_SANITIZE=address,undefined -DRELIEF_FUZZ=ON -DRELIEF_WERROR=ON \
  -DRELIEF_FUZZ_SECONDS="${RELIEF_FUZZ_SECONDS:-30}" "${launcher[@]}"
cmake --build "$build" -j2
# Leaks are reported too; abort_on_error gives a core-style stop the tests see as a crash.
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" --output-on-failure -j2 -LE nightly

#!/usr/bin/env bash
# Fails (listing each place) when a tracked C++ file differs from .clang-format's layout.
# Fix with:  git ls-files '*.cpp' '*.h' | xargs clang-format-14 -i
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format)
git ls-files '*.cpp' '*.h' | xargs "$format" --dry-run -Werror
echo "check-format: $(git ls-files '*.cpp' '*.h' | wc -l) files as .clang-format lays them out"

#!/usr/bin/env bash
# clang-tidy with the rules of .clang-tidy (naming as errors, a few bugprone checks) on the
# libraries' sources (libs/*/src, not their tests or benchmarks), through the build's
# compile_commands.json; generated headers must exist, so run it after the build. Fails on any
# finding. Usage: scripts/tidy_check.sh [BUILD_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
if [ ! -f "$BUILD/compile_commands.json" ]; then
  echo "tidy-check: $BUILD/compile_commands.json missing (configure with CMake first)" >&2
  exit 1
fi
start=$(date +%s)
if ! run-clang-tidy -p "$BUILD" -j"$(nproc)" -quiet \
    "^$ROOT/libs/[a-z_]+/src/(?!.*_(test|bench)\.cpp$).*\.cpp$" >"$BUILD/clang-tidy.log" 2>&1; then
  grep -E '(error|warning): ' "$BUILD/clang-tidy.log" | sort -u >&2 || cat "$BUILD/clang-tidy.log" >&2
  echo "tidy-check: findings above (full log $BUILD/clang-tidy.log)" >&2
  exit 1
fi
echo "tidy-check: libs clean ($(( $(date +%s) - start )) s)"

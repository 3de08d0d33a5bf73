#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every unit, multi-process and
# end-to-end test with ctest, then the sanitizer and fuzzing stage (scripts/sanitize.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
# Cheap checks first: formatting (2 s, after setup has installed clang-format), then the build
# and clang-tidy on the libraries (it needs the generated headers), then every test.
"$ROOT/scripts/setup.sh"
"$ROOT/scripts/format_check.sh"
"$ROOT/scripts/build.sh"
"$ROOT/scripts/tidy_check.sh"
cd "$ROOT/build"
# Stale shared-memory segments of killed runs would confuse Fast DDS.
fastdds shm clean >/dev/null 2>&1 || true
ctest --output-on-failure -j2 "$@"
# Then the clang ASan + UBSan build in build-fuzz/: the libraries' unit tests, one multi-process
# test and a bounded run of every fuzz target (scripts/sanitize.sh; COGMAP_SANITIZE=0 skips it).
if [ "${COGMAP_SANITIZE:-1}" != "0" ]; then
  "$ROOT/scripts/sanitize.sh"
fi

#!/usr/bin/env bash
# Configures and builds cogmap into build/ (Release, Ninja); executables land in build/bin/.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
"$ROOT/scripts/setup.sh"
cmake -S "$ROOT" -B "$ROOT/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOGMAP_ONLY= >/dev/null
ninja -C "$ROOT/build" -j"$(nproc)"

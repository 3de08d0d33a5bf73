#!/usr/bin/env bash
# The main job on the embedded default: installs what is missing, builds, renders the built-in
# synthetic city, runs every brain region as its own process in lockstep, writes the map, the
# run files and a report (metrics.json, report/*.png) into out/city.
#   scripts/demo.sh [--full-res] [--frames N] [--out DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$ROOT/out/city"
FRAMES=""
FULL=0
while [ $# -gt 0 ]; do
  case "$1" in
    --full-res) FULL=1 ;;
    --frames) FRAMES="--frames $2"; shift ;;
    --out) OUT="$2"; shift ;;
    -h|--help) sed -n 2,6p "$0"; exit 0 ;;
    *) echo "demo.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
"$ROOT/scripts/build.sh"
BIN="$ROOT/build/bin"
DATA="$ROOT/data/city$([ $FULL = 1 ] && echo _full || echo _half)"
if [ ! -f "$DATA/.complete" ]; then
  if [ $FULL = 1 ]; then
    "$BIN/cogmap" synth --route city --out "$DATA"
  else
    # Half KITTI resolution (620x188, fx 359.428, same 0.537 m baseline): 4x faster to render
    # and to track on two cores.
    mkdir -p "$DATA"
    printf "P0: 359.428 0 303.5964 0 0 359.428 92.60785 0 0 0 1 0\nP1: 359.428 0 303.5964 -193.0724 0 359.428 92.60785 0 0 0 1 0\n" > "$DATA.calib"
    "$BIN/cogmap" synth --route city --out "$DATA" --calib "$DATA.calib" --width 620 --height 188
  fi
  touch "$DATA/.complete"
fi
fastdds shm clean >/dev/null 2>&1 || true
time "$BIN/cogmap" run --dataset "$DATA" --out "$OUT" $FRAMES
echo "outputs: $OUT (map_poses.txt, vo_poses.txt, loops.csv, trace.csv, codes.csv, map.pb, metrics.json, report/)"

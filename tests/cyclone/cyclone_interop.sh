#!/usr/bin/env bash
# An independent DDS implementation reads a run: Eclipse Cyclone DDS (cogmap-cyclone-sub, C types
# from idl/cogmap.idl by Cyclone's idlc) subscribes to every topic of a short synthetic
# `cogmap run` and checks HdState (shape from the config, one bump, bump = heading field) and
# PlaceCode (n_cells, mean = sparsity = a from the config, ids ascending), frame numbers
# increasing per producer, CRC32 of every stereo frame. Alongside, `cogmap topics --all` must list
# every topic as live, `cogmap echo all --json` must print every topic type and `cogmap echo`
# HdState and PlaceCode in human form. Exit 77 = skipped.
set -euo pipefail

# Cyclone's discovery of a Fast DDS writer can lose the race against a 4-second run on a loaded
# machine: 2 of 10 clean-clone CI runs saw a whole topic with 0 samples and no writer listed
# (cogmap/dg/code; once every topic), never a wrong sample. So a failed attempt is repeated
# once; a real fault fails both and the first attempt's reason stays in the log.
if [[ -z "${COGMAP_CYCLONE_ATTEMPT:-}" ]]; then
  rc=0
  for attempt in 1 2; do
    COGMAP_CYCLONE_ATTEMPT=$attempt bash "$0" "$@" && exit 0 || rc=$?
    [[ "$rc" == 77 ]] && exit 77
    echo "[cyclone] attempt $attempt of 2 failed (exit $rc)"
  done
  exit "$rc"
fi

SRC="${COGMAP_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
BIN="${COGMAP_BIN_DIR:-$SRC/build/bin}"
SUB="${COGMAP_CYCLONE_SUB:-$BIN/../tests/cogmap-cyclone-sub}"
FRAMES="${COGMAP_CYCLONE_FRAMES:-30}"
DOMAIN="${COGMAP_CYCLONE_DOMAIN:-87}"
CONFIG="$SRC/config/default.yaml"

log() { echo "[cyclone] $*"; }
fail() {
  echo "[cyclone] FAIL: $*" >&2
  exit 1
}
for b in "$BIN/cogmap" "$BIN/cogmap-synth" "$SUB"; do
  [[ -x "$b" ]] || { log "skipped: $b not built"; exit 77; }
done

WORK="$(mktemp -d /tmp/cogmap_cyclone.XXXXXX)"
PIDS=()
cleanup() {
  local p
  for p in "${PIDS[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  if [[ "${COGMAP_CYCLONE_KEEP:-0}" == 1 ]]; then echo "[cyclone] kept $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
bg() { # bg LOG CMD...: starts CMD in the background; its pid in $BG_PID
  local out="$1"
  shift
  "$@" > "$out" 2>&1 &
  BG_PID=$!
  PIDS+=("$BG_PID")
}
wait_rc() { # wait_rc PID: exit code of PID (one of ours) in $RC (no subshell: it must wait)
  RC=0
  wait "$1" || RC=$?
}
# section_value SECTION KEY: a top-level value of one region's section in config/default.yaml.
section_value() {
  awk -v sec="$1:" -v key="  $2:" '$0 == sec {s = 1; next} /^[a-z]/ {s = 0}
    s && index($0, key) == 1 {print $2; exit}' "$CONFIG"
}
N_THETA="$(section_value hd n_theta)"
N_NU="$(section_value hd n_nu)"
N_CELLS="$(section_value dg n_cells)"
SPARSITY="$(section_value dg sparsity)"
[[ -n "$N_THETA" && -n "$N_NU" && -n "$N_CELLS" && -n "$SPARSITY" ]] ||
  fail "cannot read hd/dg values from $CONFIG"
log "expect HdState [$N_NU][$N_THETA], PlaceCode of $N_CELLS cells with sparsity $SPARSITY"

# Half KITTI resolution (as tests/e2e_test.cpp): ~230 KB stereo frames, a quick render.
CALIB="$WORK/calib_half.txt"
printf '%s\n' "P0: 359.428 0 303.5964 0 0 359.428 92.60785 0 0 0 1 0" \
  "P1: 359.428 0 303.5964 -193.0724 0 359.428 92.60785 0 0 0 1 0" > "$CALIB"
"$BIN/cogmap" synth --route city --out "$WORK/city" --frames "$FRAMES" --calib "$CALIB" \
  --width 620 --height 188 > "$WORK/synth.log" 2>&1 || fail "synth: $(tail -3 "$WORK/synth.log")"
log "rendered $FRAMES synthetic frames"

# Listeners first (they read TRANSIENT_LOCAL anyway). Few participants: each one adds discovery
# traffic to the run's start-up.
bg "$WORK/cyclone.txt" "$SUB" --domain "$DOMAIN" --frames "$FRAMES" --timeout 300 --verbose \
  --hd-shape "$N_NU" "$N_THETA" --dg "$N_CELLS" "$SPARSITY"
SUB_PID=$BG_PID
bg "$WORK/echo_all.json" "$BIN/cogmap" echo all --json --count 1 --domain "$DOMAIN" --timeout 300
ECHO_JSON=$BG_PID
bg "$WORK/echo_human.txt" "$BIN/cogmap" echo cogmap/hd/state cogmap/dg/code --count 1 \
  --domain "$DOMAIN" --timeout 300
ECHO_HUMAN=$BG_PID
# Discovery over the whole start-up of the run (an endpoint once seen stays listed).
bg "$WORK/topics.txt" "$BIN/cogmap" topics --all --wait 20 --domain "$DOMAIN"
TOPICS_PID=$BG_PID
sleep 1

bg "$WORK/run.log" "$BIN/cogmap" run --dataset "$WORK/city" --out "$WORK/run" --domain "$DOMAIN" \
  --config "$CONFIG" --no-report
wait_rc "$BG_PID"
[[ "$RC" == 0 ]] || fail "cogmap run exited $RC: $(tail -5 "$WORK/run.log")"
log "$(tail -1 "$WORK/run.log")"

wait_rc "$SUB_PID"
cat "$WORK/cyclone.txt"
[[ "$RC" == 0 ]] || fail "Cyclone subscriber exited $RC"
TOPICS=(cogmap/frames/stereo cogmap/vo/odometry cogmap/localview/activation cogmap/hd/state
  cogmap/grid/state cogmap/dg/code cogmap/map/update cogmap/control/frame_done
  cogmap/control/command cogmap/health)
# The summary lines: "<topic> <type> samples N frames a..b ... errors E".
samples_of() { awk -v t="$1" '$1 == t && $3 == "samples" {print $4}' "$WORK/cyclone.txt"; }
for t in "${TOPICS[@]}"; do
  n="$(samples_of "$t")"
  [[ -n "$n" && "$n" -gt 0 ]] && continue
  # The player starts as soon as vo and localview match and may finish a short run before
  # Cyclone has discovered it (seen with 5 frames): its topics are reported, not required.
  case "$t" in
    cogmap/frames/stereo | cogmap/control/command) log "note: Cyclone received no $t" ;;
    *) fail "Cyclone received no $t" ;;
  esac
done
[[ "$(samples_of cogmap/hd/state)" == "$FRAMES" ]] || fail "HdState: not $FRAMES samples"
[[ "$(samples_of cogmap/dg/code)" == "$FRAMES" ]] || fail "PlaceCode: not $FRAMES samples"
[[ "$(samples_of cogmap/grid/state)" == "$((3 * FRAMES))" ]] || fail "GridState: not 3 x $FRAMES"
for t in cogmap/hd/state cogmap/dg/code; do
  grep -q "^$t .* frames 0\.\.$((FRAMES - 1)) " "$WORK/cyclone.txt" ||
    fail "$t: frames not 0..$((FRAMES - 1))"
done
log "Cyclone DDS received every topic; HdState and PlaceCode: $FRAMES samples each, all sane"

wait_rc "$TOPICS_PID"
cat "$WORK/topics.txt"
[[ "$RC" == 0 ]] || fail "cogmap topics exited $RC"
for t in "${TOPICS[@]}"; do
  grep -q "^$t  \[cogmap::msg::[A-Za-z]*\]  qos .* publisher" "$WORK/topics.txt" ||
    fail "cogmap topics: $t not live"
done
log "cogmap topics --all: every topic live"

wait_rc "$ECHO_JSON"
[[ "$RC" == 0 ]] || fail "cogmap echo all --json exited $RC: $(tail -3 "$WORK/echo_all.json")"
for t in "${TOPICS[@]}"; do
  [[ "$(grep -c "^{\"topic\":\"$t\",\"header\":{\"frame_seq\":" "$WORK/echo_all.json")" == 1 ]] ||
    fail "cogmap echo all --json: not one JSON line for $t"
done
if command -v python3 > /dev/null; then
  python3 - "$WORK/echo_all.json" "$N_NU" "$N_THETA" "$N_CELLS" << 'EOF' ||
import json, sys
path, n_nu, n_theta, n_cells = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
for line in open(path):
    if not line.startswith("{"):
        continue  # stderr shares the log: a reader echo no longer drains warns there
    m = json.loads(line)
    if m["topic"] == "cogmap/hd/state":
        assert m["activity"]["shape"] == [n_nu, n_theta], m["activity"]
    if m["topic"] == "cogmap/dg/code":
        assert m["n_cells"] == n_cells and len(m["ids"]) == len(m["rates"]), m
EOF
    fail "cogmap echo --json output does not parse as expected"
fi
log "cogmap echo all --json: one sample of every topic type"

wait_rc "$ECHO_HUMAN"
[[ "$RC" == 0 ]] || fail "cogmap echo (human form) exited $RC"
cat "$WORK/echo_human.txt"
grep -q "^  activity: \[$N_NU x $N_THETA\] min " "$WORK/echo_human.txt" || fail "human HdState form"
grep -q "^  n_cells: $N_CELLS$" "$WORK/echo_human.txt" || fail "human PlaceCode form"
log "cogmap echo (human form): HdState and PlaceCode"
log "passed"

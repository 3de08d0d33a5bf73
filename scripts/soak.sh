#!/usr/bin/env bash
# Soak: memory of every region over a long run, and shared memory after kill -9.
#   1. free:     `cogmap run --realtime --rate R` for M minutes of input (the dataset played
#                forwards and back as long as needed; R = 10 on a 10 Hz dataset is 100 Hz input);
#   2. lockstep: one long lockstep run (--lockstep-frames, default the whole dataset);
#   3. kill:     a lockstep run whose vo is killed with -9 (the launcher restarts the pipeline),
#                then a run whose launcher and every region are killed with -9 at once, then a
#                short run (which removes dead processes' shared memory first); the /dev/shm
#                entries that appeared and that no live process holds are "left behind".
# RSS (VmRSS from /proc) of the launcher and every region is sampled every --interval s into
# OUT/rss.csv; the report gives, per region, the growth after the warm-up per stored place
# (view) and per 1000 frames. Regions that do not hold the map (player, vo, dg, the launcher)
# must not grow more than --max-other-mb; a run that fails, a region that grows, or an entry
# left in /dev/shm fails the soak (exit 1).
# Usage: scripts/soak.sh --dataset D --out OUT [--minutes 10] [--rate 10] [--lockstep-frames N]
#          [--kill-frames 120] [--domain 0] [--interval 2] [--max-other-mb 8] [--quick]
#          [--phases free,lockstep,kill] [--config YAML]
# --quick: the bounded version (0.5 min free, 300 lockstep frames, 60 kill frames).
# Spawns DDS processes on --domain: use a domain no other run uses.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${COGMAP_BIN_DIR:-$ROOT/build/bin}"
RSS="$ROOT/scripts/soak_rss.py"
DATASET="" OUT="" MINUTES=10 RATE=10 LOCK_FRAMES="" KILL_FRAMES=120 DOMAIN="${COGMAP_DOMAIN:-0}"
INTERVAL=2 MAX_OTHER=8 PHASES=free,lockstep,kill CONFIG="$ROOT/config/default.yaml"
while (($#)); do
  case "$1" in
    --dataset) DATASET="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --minutes) MINUTES="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --lockstep-frames) LOCK_FRAMES="$2"; shift 2 ;;
    --kill-frames) KILL_FRAMES="$2"; shift 2 ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --interval) INTERVAL="$2"; shift 2 ;;
    --max-other-mb) MAX_OTHER="$2"; shift 2 ;;
    --phases) PHASES="$2"; shift 2 ;;
    --config) CONFIG="$2"; shift 2 ;;
    --quick) MINUTES=0.5; LOCK_FRAMES=300; KILL_FRAMES=60; INTERVAL=1; shift ;;
    -h | --help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "soak: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -n "$DATASET" && -n "$OUT" ]] || { echo "soak: --dataset and --out are required" >&2; exit 2; }
[[ -f "$DATASET/times.txt" ]] || { echo "soak: $DATASET/times.txt: no such file" >&2; exit 2; }
mkdir -p "$OUT"
rm -f "$OUT/rss.csv"
log() { echo "[$(date +%H:%M:%S)] soak: $*"; }
FAILED=0

# run_sampled PHASE RUN_OUT ARGS...: `cogmap run ARGS` with its RSS sampled; fails on non-zero exit.
run_sampled() {
  local phase="$1" run_out="$2" rc=0 t0=$SECONDS pid sampler
  shift 2
  "$BIN/cogmap" run --out "$run_out" --domain "$DOMAIN" --config "$CONFIG" --no-report "$@" \
    > "$run_out.log" 2>&1 &
  pid=$!
  python3 "$RSS" sample --pid "$pid" --out "$run_out" --csv "$OUT/rss.csv" --phase "$phase" \
    --interval "$INTERVAL" &
  sampler=$!
  wait "$pid" || rc=$?
  wait "$sampler" || true
  log "$phase: exit $rc after $((SECONDS - t0)) s: $(tail -1 "$run_out.log")"
  ((rc == 0)) || FAILED=1
}

# Frames the player sends at the dataset's rate: rate factor R on a dataset of H Hz is R*H Hz.
dataset_hz() { awk 'NR == 1 { t0 = $1 } { t = $1; n = NR } END { print (n - 1) / (t - t0) }' \
  "$DATASET/times.txt"; }

if [[ ",$PHASES," == *",free,"* ]]; then
  hz="$(dataset_hz)"
  frames="$(awk -v m="$MINUTES" -v r="$RATE" -v h="$hz" 'BEGIN { printf "%d", m * 60 * r * h }')"
  log "free: $MINUTES min at $(awk -v r="$RATE" -v h="$hz" 'BEGIN { print r * h }') Hz input = $frames frames"
  rm -rf "$OUT/looped" "$OUT/free"
  python3 "$RSS" loop --dataset "$DATASET" --to "$OUT/looped" --frames "$frames"
  run_sampled free "$OUT/free" --dataset "$OUT/looped" --realtime --rate "$RATE"
  python3 - "$OUT/free/health.json" << 'EOF' || true
import json, sys
h = json.load(open(sys.argv[1]))
print("free: frames processed / dropped per region: " + ", ".join(
    f"{k} {v['frames_processed']}/{v['frames_dropped']}" for k, v in sorted(h.items())
    if isinstance(v, dict) and "frames_processed" in v))
EOF
fi

if [[ ",$PHASES," == *",lockstep,"* ]]; then
  rm -rf "$OUT/lockstep"
  log "lockstep: ${LOCK_FRAMES:-all} frames"
  run_sampled lockstep "$OUT/lockstep" --dataset "$DATASET" ${LOCK_FRAMES:+--frames "$LOCK_FRAMES"}
fi

if [[ -s "$OUT/rss.csv" ]]; then
  python3 "$RSS" report --csv "$OUT/rss.csv" --max-other-mb "$MAX_OTHER" | tee "$OUT/rss_report.txt" ||
    FAILED=1
fi

# wait_frame RUN_OUT FRAME PID: until the experience map has a recovery checkpoint of FRAME or
# later (the newest two are kept), or the run ended.
newest_ckpt() {
  find "$1/state/recovery" -name 'expmap.*.ckpt' 2> /dev/null |
    sed -E 's/.*expmap\.([0-9]+)\.ckpt/\1/' | sort -n | tail -1
}
wait_frame() {
  local deadline=$((SECONDS + 300))
  until (($(newest_ckpt "$1" || true) + 0 >= $2)); do
    kill -0 "$3" 2> /dev/null || return 1
    ((SECONDS < deadline)) || return 1
    sleep 0.1
  done
}
children() { ps -o pid= --ppid "$1" | tr -d ' '; }

if [[ ",$PHASES," == *",kill,"* ]]; then
  sed -e 's/^  checkpoint_every: .*/  checkpoint_every: 10/' "$CONFIG" \
    > "$OUT/kill_config.yaml"
  ls -1 /dev/shm > "$OUT/shm_before.txt"
  log "kill: $(wc -l < "$OUT/shm_before.txt") entries in /dev/shm before"
  rm -rf "$OUT/kill_vo" "$OUT/kill_all"
  "$BIN/cogmap" run --dataset "$DATASET" --frames "$KILL_FRAMES" --out "$OUT/kill_vo" \
    --domain "$DOMAIN" --config "$OUT/kill_config.yaml" --no-report > "$OUT/kill_vo.log" 2>&1 &
  run=$!
  if wait_frame "$OUT/kill_vo" 19 "$run"; then
    vo="$(pgrep -P "$run" -f -- "--name vo( |$)" | head -1)"
    log "kill: kill -9 vo (pid $vo) after frame $(newest_ckpt "$OUT/kill_vo")"
    kill -9 "$vo"
  fi
  rc=0
  wait "$run" || rc=$?
  log "kill: run with vo killed: exit $rc: $(tail -1 "$OUT/kill_vo.log")"
  ((rc == 0)) || FAILED=1
  # The launcher and every region at once (a machine's power cut, an OOM kill of the group).
  "$BIN/cogmap" run --dataset "$DATASET" --frames "$KILL_FRAMES" --out "$OUT/kill_all" \
    --domain "$DOMAIN" --config "$OUT/kill_config.yaml" --no-report > "$OUT/kill_all.log" 2>&1 &
  run=$!
  if wait_frame "$OUT/kill_all" 19 "$run"; then
    pids="$(children "$run")"
    log "kill: kill -9 of the launcher (pid $run) and its $(echo "$pids" | wc -w) processes" \
      "after frame $(newest_ckpt "$OUT/kill_all")"
    # shellcheck disable=SC2086
    kill -9 "$run" $pids
  else
    log "kill: the run did not reach frame 19: $(tail -2 "$OUT/kill_all.log")"
    FAILED=1
  fi
  wait "$run" 2> /dev/null || true
  sleep 1
  # What a pipeline killed at once leaves (nobody was there to remove it) ...
  python3 "$RSS" shm --before "$OUT/shm_before.txt" > "$OUT/shm_killed.txt"
  log "kill: right after the kill -9, $(tail -1 "$OUT/shm_killed.txt")"
  # ... the next `cogmap run` removes before it starts; after it, none may be left.
  rm -rf "$OUT/next"
  "$BIN/cogmap" run --dataset "$DATASET" --frames 5 --out "$OUT/next" --domain "$DOMAIN" \
    --config "$CONFIG" --no-report > "$OUT/next.log" 2>&1 || FAILED=1
  log "kill: the next run: $(grep -h "shared-memory" "$OUT/next.log" | head -1)"
  python3 "$RSS" shm --before "$OUT/shm_before.txt" | tee "$OUT/shm_report.txt"
  grep -q "^shm: 0 entries" "$OUT/shm_report.txt" || FAILED=1
fi

((FAILED == 0)) && log "PASS" || log "FAIL"
exit "$FAILED"

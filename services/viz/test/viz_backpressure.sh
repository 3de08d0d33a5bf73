#!/usr/bin/env bash
# Does cogmap-viz slow or change a lockstep run? Runs the same dataset N times in each of four
# settings, interleaved (so that load from elsewhere on the machine hits all of them alike):
#   plain    no viewer;
#   stalled  cogmap-viz subscribed, with two stalled HTTP clients only (one never reads its
#            answer, one never finishes its request);
#   browser  as stalled, plus headless Chromium showing the page for the whole run (niced: on a
#            2-core machine the browser itself competes with the regions for CPU);
#   frozen   cogmap-viz stopped with SIGSTOP for the whole run (a subscriber that never reads).
# Prints frames/s of every run, the viewer's CPU time, and checks that all outputs are byte-identical to the first run.
# Timing only (not a ctest): usage  viz_backpressure.sh DATASET [N=3] [FRAMES=all]
# Env: COGMAP_BIN_DIR (build/bin), COGMAP_SOURCE_DIR (.), VIZ_CONFIG (config/default.yaml).
set -uo pipefail
DATASET=$1
N=${2:-3}
FRAMES=${3:--1}
BIN=${COGMAP_BIN_DIR:-build/bin}
SRC=${COGMAP_SOURCE_DIR:-$(pwd)}
export COGMAP_SOURCE_DIR=$SRC
DIR=$(mktemp -d /tmp/cogmap_viz_bp.XXXXXX)
DOMAIN=$((150 + $$ % 80))
FILES="vo_poses.txt map_poses.txt loops.csv trace.csv codes.csv"
CHROMIUM=$(command -v chromium || true)

body() {  # path: one GET, body printed
  exec 5<>"/dev/tcp/127.0.0.1/$PORT" || return 1
  printf 'GET %s HTTP/1.0\r\nHost: x\r\n\r\n' "$1" >&5
  sed '1,/^\r$/d' <&5
  exec 5<&-
}

start_viewer() {
  "$BIN/cogmap-viz" --domain "$DOMAIN" --port 0 >"$DIR/$1.viewer.log" 2>&1 &
  VIZ=$!
  PORT=""
  for _ in $(seq 100); do
    PORT=$(grep -o 'http://127.0.0.1:[0-9]*' "$DIR/$1.viewer.log" | sed 's/.*://')
    [ -n "$PORT" ] && break
    sleep 0.1
  done
}

run() {  # name
  local extra=()
  [ "$FRAMES" -ge 0 ] && extra=(--frames "$FRAMES")
  "$BIN/cogmap" run --dataset "$DATASET" --out "$DIR/$1" --domain "$DOMAIN" --no-report \
    --config "${VIZ_CONFIG:-$SRC/config/default.yaml}" "${extra[@]}" >"$DIR/$1.log" 2>&1
}

fps() { grep -o '"frames_per_s": [0-9.]*' "$DIR/$1/run_info.json" | sed 's/.*: //'; }

declare -A RATES
for i in $(seq "$N"); do
  run "plain$i"
  echo "plain$i: $(fps "plain$i") frames/s"
  RATES[plain]+=" $(fps "plain$i")"

  for mode in stalled browser; do
    start_viewer "$mode$i"
    exec 6<>"/dev/tcp/127.0.0.1/$PORT"
    exec 7<>"/dev/tcp/127.0.0.1/$PORT"
    printf 'GET /panel/camera HTTP/1.1\r\nHost: x\r\n\r\n' >&6
    printf 'GET /api/state HTTP/1.1\r\nHost: x\r\n' >&7
    CHROME=""
    if [ $mode = browser ] && [ -n "$CHROMIUM" ]; then
      nice -n 19 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
        --user-data-dir="$DIR/chromium$i" --remote-debugging-port=0 \
        "http://127.0.0.1:$PORT/" >"$DIR/chromium$i.log" 2>&1 &
      CHROME=$!
    fi
    run "$mode$i"
    stats=$(body /api/stats)
    cpu=$(awk -v hz="$(getconf CLK_TCK)" '{ printf "%.2f", ($14 + $15) / hz }' "/proc/$VIZ/stat")
    echo "$mode$i: $(fps "$mode$i") frames/s; viewer CPU ${cpu} s, served \
$(echo "$stats" | grep -o '"images": *[0-9]*' | sed 's/.*: *//') images, \
$(echo "$stats" | grep -o '"polls": *[0-9]*' | sed 's/.*: *//') state polls"
    [ -n "$CHROME" ] && kill $CHROME && wait $CHROME 2>/dev/null
    exec 6<&- 7<&-
    kill $VIZ
    wait $VIZ
    RATES[$mode]+=" $(fps "$mode$i")"
  done

  start_viewer "frozen$i"
  kill -STOP $VIZ
  run "frozen$i"
  kill -CONT $VIZ
  kill $VIZ
  wait $VIZ
  echo "frozen$i: $(fps "frozen$i") frames/s"
  RATES[frozen]+=" $(fps "frozen$i")"
done

for k in plain stalled browser frozen; do
  echo "$k frames/s:${RATES[$k]}  (mean $(echo "${RATES[$k]}" | awk '{ s = 0; for (i = 1; i <= NF; ++i) s += $i; printf "%.2f", s / NF }'))"
done
status=0
for d in "$DIR"/plain* "$DIR"/stalled* "$DIR"/browser* "$DIR"/frozen*; do
  [ -d "$d" ] || continue
  for f in $FILES; do
    if ! cmp -s "$DIR/plain1/$f" "$d/$f"; then
      echo "DIFFERENT: $(basename "$d")/$f"
      status=1
    fi
  done
done
[ $status = 0 ] && echo "all $((4 * N)) runs byte-identical ($FILES)"
rm -rf "$DIR"
exit $status

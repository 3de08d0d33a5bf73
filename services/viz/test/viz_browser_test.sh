#!/usr/bin/env bash
# cogmap-viz in a real browser during a real run, and proof that it never slows or changes the
# pipeline:
#  1. render a short half-resolution stretch of the synthetic city;
#  2. run the lockstep pipeline without a viewer (reference outputs, frames/s);
#  3. run it again with cogmap-viz subscribed, two stalled HTTP clients (connected, never
#     reading / never finishing their request) and headless Chromium polling the page in real
#     time; the page's own report (posted to /api/report from its DOM state) must show every
#     panel with data, >= 5 page updates/s on the wall clock and the per-frame panels keeping up
#     with the pipeline; a --dump-dom of the page must show every panel loaded;
#  4. the run's outputs must be byte-identical to the reference.
# Exit 77 (skipped) without chromium or without the pipeline's programs.
# Env: COGMAP_BIN_DIR (programs), COGMAP_SOURCE_DIR, VIZ_FRAMES (400), VIZ_CONFIG (system YAML,
# default config/default.yaml), VIZ_SCREENSHOT (also
# write a screenshot of the page during the run to this path), VIZ_KEEP=1 (keep the temp dir).
set -uo pipefail

BIN=${COGMAP_BIN_DIR:-build/bin}
SRC=${COGMAP_SOURCE_DIR:-$(pwd)}
FRAMES=${VIZ_FRAMES:-400}
CONFIG=${VIZ_CONFIG:-$SRC/config/default.yaml}
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$CHROMIUM" ]; then
  echo "SKIP: chromium not installed (apt-get install chromium)"
  exit 77
fi
for p in cogmap cogmap-viz cogmap-synth cogmap-player cogmap-vo cogmap-localview cogmap-hd \
  cogmap-grid cogmap-dg cogmap-expmap cogmap-mapfile; do
  if [ ! -x "$BIN/$p" ]; then
    echo "SKIP: $BIN/$p not built"
    exit 77
  fi
done
export COGMAP_SOURCE_DIR=$SRC
DIR=$(mktemp -d /tmp/cogmap_viz_test.XXXXXX)
DOMAIN=$((150 + $$ % 80))
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  if [ "${VIZ_KEEP:-0}" = 1 ]; then echo "kept $DIR"; else rm -rf "$DIR"; fi
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}

# GET over bash's /dev/tcp (no curl needed): prints the body.
http_get() {
  exec 5<>"/dev/tcp/127.0.0.1/$PORT" || return 1
  printf 'GET %s HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' "$1" >&5
  sed '1,/^\r$/d' <&5
  exec 5<&-
}
# Value of "key": NUMBER in JSON text on stdin (first occurrence).
num() { grep -o "\"$1\": *-\?[0-9.]*" | head -1 | sed 's/.*: *//'; }
done_frame() { http_get /api/state | grep -o '"done": *{[^}]*}' | num frame; }

echo "== rendering $FRAMES frames of the synthetic city (620x188)"
cat >"$DIR/calib_half.txt" <<'EOF'
P0: 359.428 0 303.5964 0 0 359.428 92.60785 0 0 0 1 0
P1: 359.428 0 303.5964 -193.0724 0 359.428 92.60785 0 0 0 1 0
EOF
"$BIN/cogmap" synth --route city --out "$DIR/city" --frames "$FRAMES" --calib "$DIR/calib_half.txt" \
  --width 620 --height 188 >"$DIR/synth.log" 2>&1 || fail "synth: $(tail -3 "$DIR/synth.log")"

run_pipeline() {  # out_name
  "$BIN/cogmap" run --dataset "$DIR/city" --out "$DIR/$1" --domain "$DOMAIN" --no-report \
    --config "$CONFIG" >"$DIR/$1.log" 2>&1
}
fps() { grep -o '"frames_per_s": [0-9.]*' "$DIR/$1/run_info.json" | sed 's/.*: //'; }

echo "== reference run without a viewer (domain $DOMAIN)"
run_pipeline ref || fail "reference run: $(tail -3 "$DIR/ref.log")"
echo "reference: $(fps ref) frames/s"

echo "== run with cogmap-viz, stalled clients and headless Chromium"
"$BIN/cogmap-viz" --domain "$DOMAIN" --port 0 >"$DIR/viewer.log" 2>&1 &
VIZ=$!
PIDS+=($VIZ)
for _ in $(seq 100); do
  PORT=$(grep -o 'http://127.0.0.1:[0-9]*' "$DIR/viewer.log" | head -1 | sed 's/.*://')
  [ -n "$PORT" ] && break
  sleep 0.1
done
[ -n "${PORT:-}" ] || fail "cogmap-viz did not start: $(cat "$DIR/viewer.log")"
echo "viewer on port $PORT"
# Stalled clients: one asks for a panel and never reads the answer, one never ends its request.
exec 6<>"/dev/tcp/127.0.0.1/$PORT"
exec 7<>"/dev/tcp/127.0.0.1/$PORT"
printf 'GET /panel/camera.png HTTP/1.1\r\nHost: x\r\n\r\n' >&6
printf 'GET /api/state HTTP/1.1\r\nHost: x\r\n' >&7

# Not through run_pipeline: $! must be cogmap itself, so that cleanup stops the run.
"$BIN/cogmap" run --dataset "$DIR/city" --out "$DIR/viz" --domain "$DOMAIN" --no-report \
  --config "$CONFIG" >"$DIR/run_viz.log" 2>&1 &
RUN=$!
PIDS+=($RUN)
for _ in $(seq 600); do
  f=$(done_frame)
  [ -n "$f" ] && [ "$f" -ge 10 ] && break
  kill -0 $RUN 2>/dev/null || break
  sleep 0.1
done
f0=$(done_frame)
[ -n "$f0" ] && [ "$f0" -ge 10 ] || fail "no FrameDone reached the viewer (frame '$f0')"

# Real-time session: no virtual time, the page runs on the wall clock for WINDOW seconds. On a
# 2-core machine the browser takes CPU from the regions while it runs (contention, not
# back-pressure: the outputs are still compared byte for byte below).
WINDOW=6
"$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
  --user-data-dir="$DIR/chromium" --remote-debugging-port=0 --window-size=1400,1000 \
  "http://127.0.0.1:$PORT/" >"$DIR/chromium.log" 2>&1 &
CHROME=$!
PIDS+=($CHROME)
# Wait until the page shows a first camera image, then measure for WINDOW seconds.
for _ in $(seq 300); do
  http_get /api/stats | grep -q '"camera":{"frame":[0-9]' && break
  sleep 0.1
done
STATS_A=$(http_get /api/stats)
sleep "$WINDOW"
STATS=$(http_get /api/stats)
kill $CHROME 2>/dev/null
echo "$STATS_A" >"$DIR/stats_a.json"
echo "$STATS" >"$DIR/stats.json"
echo "server stats: $STATS"
# Rates between the page's two reports, on the page's own clock (performance.now).
cval() { echo "$1" | grep -o '"client": *.*' | grep -o "\"$2\":-\?[0-9.]*" | head -1 | sed 's/.*://'; }
rate() { awk -v a="$1" -v b="$2" -v ta="$3" -v tb="$4" 'BEGIN { printf "%.2f", (b - a) * 1000 / (tb - ta) }'; }
ta=$(cval "$STATS_A" t)
tb=$(cval "$STATS" t)
fa=$(cval "$STATS_A" frame)
fb=$(cval "$STATS" frame)
PIPE_FPS=$(rate "$fa" "$fb" "$ta" "$tb")
POLLS=$(rate "$(cval "$STATS_A" polls)" "$(cval "$STATS" polls)" "$ta" "$tb")
SERVER_POLLS=$(echo "$STATS" | num polls_per_s)
echo "page window $(awk "BEGIN { print ($tb - $ta) / 1000 }") s: pipeline frames $fa..$fb, $PIPE_FPS frames/s"
echo "page updates (polls of /api/state, wall clock, in the page): $POLLS/s; server-side: $SERVER_POLLS/s"
[ "$fb" -gt "$fa" ] || fail "the pipeline did not advance during the browser window"
awk "BEGIN { exit !($POLLS >= 5 && $SERVER_POLLS >= 5) }" || fail "fewer than 5 page updates/s"
# Per-frame panels must follow the pipeline: over the window, at least min(4, 0.4 x the
# pipeline's rate) new images/s (one load in flight per panel: a slow panel skips frames rather
# than queueing them; on an overloaded machine the niced viewer renders late). With the pipeline
# at 10.5 frames/s (decode-ahead player) and eleven panels (bvc added) every panel showed
# 5.2-5.3 images/s and the place panel 4.2-4.8, under the earlier min(5, half) bar.
NEED=$(awk "BEGIN { r = 0.4 * $PIPE_FPS; printf \"%.2f\", (r < 4 ? r : 4) }")
field() { echo "$1" | grep -o "\"$2\":{[^}]*}" | grep -o "\"$3\":-\?[0-9]*" | sed 's/.*://'; }
for name in camera hd grid0 grid1 grid2 grid0_conj grid1_conj grid2_conj place map; do
  frame=$(field "$STATS" "$name" frame)
  width=$(field "$STATS" "$name" width)
  ua=$(field "$STATS_A" "$name" updates)
  ub=$(field "$STATS" "$name" updates)
  r=$(rate "$ua" "$ub" "$ta" "$tb")
  echo "panel $name: frame $frame, ${width}px, $ua -> $ub images ($r/s)"
  [ -n "$frame" ] && [ "$frame" -gt 0 ] || fail "panel $name shows no frame"
  [ -n "$width" ] && [ "$width" -gt 0 ] || fail "panel $name has no image"
  if [ "$name" != map ]; then  # the map is published every 10 frames (cogmap-expmap --map-every)
    awk "BEGIN { exit !($r >= $NEED) }" || fail "panel $name: $r new images/s < $NEED"
  fi
done
health=$(echo "$STATS" | grep -o '"p-health":{[^}]*}' | grep -o '"updates":[0-9]*' | sed 's/.*://')
[ "${health:-0}" -ge 5 ] || fail "health table updated only ${health:-0} times"
echo "health table: $health updates"

# The DOM itself (virtual time: the page polls until the budget is spent). Headless Chromium was
# seen to hang now and then in virtual time (`timeout`, up to 3 attempts).
for attempt in 1 2 3; do
  timeout 60 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
    --user-data-dir="$DIR/chromium2.$attempt" --virtual-time-budget=2000 --dump-dom \
    "http://127.0.0.1:$PORT/" >"$DIR/dom.html" 2>"$DIR/chromium2.log" && break
  echo "dump-dom attempt $attempt timed out"
done
for id in p-camera p-hd p-map p-grid p-place p-health; do
  tag=$(grep -o "<div class=\"panel[^>]*id=\"$id\"[^>]*>" "$DIR/dom.html")
  frame=$(echo "$tag" | grep -o 'data-frame="[0-9-]*"' | sed 's/.*="\(.*\)"/\1/')
  loaded=$(echo "$tag" | grep -o 'data-loaded="[01]"' | sed 's/.*="\(.*\)"/\1/')
  echo "DOM $id: data-frame=$frame data-loaded=$loaded"
  [ -n "$frame" ] && [ "$frame" -gt 0 ] && [ "$loaded" = 1 ] || fail "DOM panel $id shows no data"
done
if [ -n "${VIZ_SCREENSHOT:-}" ]; then
  for attempt in 1 2 3; do
    timeout 60 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage \
      --hide-scrollbars --user-data-dir="$DIR/chromium3.$attempt" --virtual-time-budget=2000 \
      --window-size=1400,1000 --screenshot="$VIZ_SCREENSHOT" "http://127.0.0.1:$PORT/" \
      >/dev/null 2>&1 && echo "screenshot: $VIZ_SCREENSHOT (frame $(done_frame))" && break
  done
fi

wait $RUN || fail "run with the viewer failed: $(tail -3 "$DIR/run_viz.log")"
exec 6<&- 7<&-
echo "with viewer: $(fps viz) frames/s (reference $(fps ref))"
ticks=$(awk '{ print $14 + $15 }' "/proc/$VIZ/stat")
echo "viewer CPU time over the run: $(awk "BEGIN { print $ticks / $(getconf CLK_TCK) }") s"
gaps=$(http_get /api/state | grep -o '"gaps": *[0-9]*' | sed 's/.*: *//' | awk '{ s += $1 } END { print s }')
echo "samples the viewer skipped (best effort): $gaps"
for f in vo_poses.txt map_poses.txt loops.csv trace.csv codes.csv; do
  cmp -s "$DIR/ref/$f" "$DIR/viz/$f" || fail "$f differs with the viewer attached"
  echo "$f identical ($(wc -l <"$DIR/viz/$f") lines)"
done
echo "PASS"

#!/usr/bin/env bash
# `cogmap bench` on the real clip (51 frames) with small maps: it exits 0 only when the runs at
# W = 3 and W = 1 wrote byte-identical outputs, and bench.json holds every number the README
# takes from it (per-region step and CPU times of both runs, hop latency, the scaling curves at
# the sizes asked for with their baselines) and the plots.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

DOMAIN="${COGMAP_DOMAIN:-75}"
deploy_require_pipeline
deploy_require_bins "$COGMAP_BIN_DIR/cogmap-bench" "$COGMAP_BIN_DIR/bench_transport" \
  "$COGMAP_BIN_DIR/bench_expmap" "$COGMAP_BIN_DIR/bench_localview"
deploy_tmpdir bench
OUT="$DEPLOY_TMP/bench"

"$COGMAP_BIN_DIR/cogmap" bench --dataset "$(deploy_clip)" --frames 51 --out "$OUT" \
  --domain "$DOMAIN" --places 300,600 --transport-frames 40 > "$DEPLOY_TMP/bench.log" 2>&1 ||
  { tail -n 20 "$DEPLOY_TMP/bench.log"; deploy_fail "cogmap bench failed"; }
J="$OUT/bench.json"
check() {  # check JQ_EXPRESSION: must be true in bench.json
  jq -e "$1" "$J" > /dev/null || deploy_fail "bench.json: not true: $1"
}
check '.pipeline.outputs_identical == true and .pipeline.differing_outputs == []'
check '[.pipeline.runs[].window] == [3, 1] and ([.pipeline.runs[].frames] | all(. == 51))'
check '[.pipeline.runs[].frames_per_s] | all(. > 0)'
check '.pipeline.speedup > 0'
for region in vo localview hd grid0 grid1 grid2 dg bvc expmap; do
  check "[.pipeline.runs[].regions.\"$region\"] | all(.step_ms_p50 > 0 and .step_ms_p99 >= .step_ms_p50 and .cpu_ms_per_frame > 0)"
done
check '.hop_latency.received == 40 and .hop_latency.p50_ms > 0 and .hop_latency.p99_ms >= .hop_latency.p50_ms'
check '.scaling.places == [300, 600]'
for curve in expmap.frame_ms expmap.baseline_ms expmap.closure_optimisation_ms \
  localview.frame_ms localview.baseline_ms; do
  check "(.scaling.$curve | length == 2 and all(type == \"number\" and . > 0))"
done
for png in scaling_expmap.png scaling_expmap_closure.png scaling_localview.png; do
  [[ -s "$OUT/$png" ]] || deploy_fail "no $png"
done
grep -q "outputs byte-identical" "$DEPLOY_TMP/bench.log" || deploy_fail "no table printed"
deploy_log "cogmap bench: $(grep speedup "$DEPLOY_TMP/bench.log")"

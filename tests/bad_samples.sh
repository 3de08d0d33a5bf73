#!/usr/bin/env bash
# Out-of-contract samples written into a running pipeline by a writer in the run's own DDS
# partition (tests/inject_sample.cpp) at frame ~20: each is dropped and counted as a bad message
# (health.json), and the run completes byte-identical to a run without them. Before: dg exited on
# a 900-unit sheet, NaN in T_prev_cur reached every later pose, the player raced on a FrameDone
# flood. A writer outside the run's partition does not reach the run at all.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-51}"
DOMAIN="${COGMAP_DOMAIN:-67}"
KINDS=(${COGMAP_BAD_KINDS:-grid-sheet-900 odometry-far-ahead odometry-nan-pose view-nan-score frame-done-flood})
INJECT="$COGMAP_TEST_BIN_DIR/inject_sample"
[[ -x "$INJECT" ]] || deploy_skip "inject_sample not built"
deploy_require_pipeline
deploy_tmpdir bad_samples
WORK="$DEPLOY_TMP"

deploy_log "reference: a run without bad samples ($FRAMES frames)"
deploy_reference_run "$WORK/clean" "$FRAMES" "$DOMAIN"

bad_of() {  # bad_of HEALTH_JSON: the run's bad messages, all regions
  python3 -c 'import json,sys; print(sum(r.get("bad_messages", 0) for r in json.load(open(sys.argv[1])).values()))' "$1"
}

for kind in "${KINDS[@]}" outside-partition; do
  run_id="bad-$kind-$$"
  inject=(--kind "$kind" --at 20) inject_run="$run_id"
  if [[ $kind == outside-partition ]]; then inject=(--kind odometry-nan-pose --blind 4) inject_run=; fi
  deploy_log "$kind"
  COGMAP_RUN="$run_id" deploy_bg "$WORK/$kind.log" "$COGMAP_BIN_DIR/cogmap" run \
    --dataset "$(deploy_clip)" --frames "$FRAMES" --domain "$DOMAIN" --out "$WORK/$kind" \
    --config "$COGMAP_SOURCE_DIR/config/default.yaml" --no-report
  run_pid=$DEPLOY_PID
  COGMAP_RUN="$inject_run" "$INJECT" --domain "$DOMAIN" "${inject[@]}" \
    > "$WORK/$kind.inject.log" 2>&1 || deploy_fail "$kind: $(tail -2 "$WORK/$kind.inject.log")"
  deploy_wait "$run_pid" 300
  [[ $DEPLOY_RC -eq 0 ]] || deploy_fail "$kind: the run exited $DEPLOY_RC: $(tail -3 "$WORK/$kind.log")"
  for f in "${DEPLOY_OUTPUTS[@]}"; do
    cmp -s "$WORK/clean/$f" "$WORK/$kind/$f" || deploy_fail "$kind: $f differs from the clean run"
  done
  bad=$(bad_of "$WORK/$kind/health.json")
  if [[ $kind == outside-partition ]]; then
    [[ $bad -eq 0 ]] || deploy_fail "a writer outside the run's partition reached it ($bad bad)"
  else
    [[ $bad -gt 0 ]] || deploy_fail "$kind: not counted as bad (health.json)"
  fi
  deploy_log "$kind: byte-identical, $bad bad message(s) counted"
done
deploy_log "PASS: every bad sample dropped and counted; outputs byte-identical"

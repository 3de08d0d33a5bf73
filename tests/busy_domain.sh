#!/usr/bin/env bash
# Two runs on one DDS domain must never mix (each used to take the other's frames): two
# `cogmap run` at once on one domain, over different frames of one clip, each in its own DDS
# partition (a run id), both byte-identical to the same run alone.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-51}"
SECOND_START=20
DOMAIN="${COGMAP_DOMAIN:-66}"
deploy_require_pipeline
deploy_tmpdir busy_domain
WORK="$DEPLOY_TMP"

run_args=(--dataset "$(deploy_clip)" --domain "$DOMAIN"
  --config "$COGMAP_SOURCE_DIR/config/default.yaml" --no-report)
first=(--frames "$FRAMES")
second=(--start "$SECOND_START" --frames $((FRAMES - SECOND_START)))

deploy_log "references: each run alone"
for r in first second; do
  declare -n range="$r"
  "$COGMAP_BIN_DIR/cogmap" run "${run_args[@]}" "${range[@]}" --out "$WORK/alone_$r" \
    > "$WORK/alone_$r.log" 2>&1 || deploy_fail "$r alone: $(tail -3 "$WORK/alone_$r.log")"
done

deploy_log "both at once on domain $DOMAIN"
deploy_bg "$WORK/first.log" "$COGMAP_BIN_DIR/cogmap" run "${run_args[@]}" "${first[@]}" --out "$WORK/first"
first_pid=$DEPLOY_PID
deploy_bg "$WORK/second.log" "$COGMAP_BIN_DIR/cogmap" run "${run_args[@]}" "${second[@]}" --out "$WORK/second"
second_pid=$DEPLOY_PID
for r in first second; do
  pid_var="${r}_pid"
  deploy_wait "${!pid_var}" 300
  [[ $DEPLOY_RC -eq 0 ]] || deploy_fail "the $r run: exit $DEPLOY_RC: $(tail -3 "$WORK/$r.log")"
  for f in "${DEPLOY_OUTPUTS[@]}"; do
    cmp -s "$WORK/alone_$r/$f" "$WORK/$r/$f" || deploy_fail "$f of the $r run differs from it alone"
  done
  id=$(sed -n 's/.*"run_id": *"\([^"]*\)".*/\1/p' "$WORK/$r/run_info.json")
  [[ -n "$id" ]] || deploy_fail "the $r run's run_info.json names no run_id"
done
deploy_log "PASS: two runs at once on domain $DOMAIN, each byte-identical to it alone"

#!/usr/bin/env bash
# `cogmap swap` of vo, expmap and the player one after another in one run of the real clip: each
# swap answers 0 once the new instance runs, and the five outputs are byte-identical to a run
# without swaps. A swap that cannot be done answers non-zero with the reason.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

DOMAIN="${COGMAP_DOMAIN:-71}"
FRAMES=51
deploy_require_pipeline
deploy_tmpdir swap
WORK="$DEPLOY_TMP"

deploy_log "reference: $FRAMES frames, no swap"
deploy_reference_run "$WORK/ref" "$FRAMES" "$DOMAIN"

sed 's/^  checkpoint_every: .*/  checkpoint_every: 10/' "$COGMAP_SOURCE_DIR/config/default.yaml" \
  > "$WORK/config.yaml"
"$COGMAP_BIN_DIR/cogmap" run --dataset "$(deploy_clip)" --frames "$FRAMES" --out "$WORK/run" \
  --domain "$DOMAIN" --config "$WORK/config.yaml" --no-report > "$WORK/run.log" 2>&1 &
RUN=$!
deploy_on_exit "kill -INT $RUN 2> /dev/null; wait $RUN 2> /dev/null || true"

# swap_after FRAME NAME: once the experience map has a checkpoint after FRAME, swap NAME.
swap_after() {
  deploy_wait_checkpoint "$WORK/run" "$1" "$RUN"
  deploy_log "cogmap swap $2 after frame $1"
  "$COGMAP_BIN_DIR/cogmap" swap "$2" --run "$WORK/run" > "$WORK/swap_$2.log" 2>&1 ||
    deploy_fail "cogmap swap $2 failed: $(cat "$WORK/swap_$2.log")"
}
swap_after 9 vo
swap_after 19 expmap
swap_after 29 player
rc=0
"$COGMAP_BIN_DIR/cogmap" swap nosuch --run "$WORK/run" > "$WORK/swap_nosuch.log" 2>&1 || rc=$?
[[ $rc -eq 1 ]] && grep -q "no running process named 'nosuch'" "$WORK/swap_nosuch.log" ||
  deploy_fail "a swap of no process: exit $rc, $(cat "$WORK/swap_nosuch.log")"
rc=0
wait "$RUN" || rc=$?
[[ $rc -eq 0 ]] || deploy_fail "exit $rc after the swaps: $(tail -5 "$WORK/run.log")"
for f in "${DEPLOY_OUTPUTS[@]}"; do
  cmp -s "$WORK/ref/$f" "$WORK/run/$f" || deploy_fail "$f differs from the run without swaps"
done
deploy_log "PASS: vo, expmap and the player swapped; the five outputs byte-identical"

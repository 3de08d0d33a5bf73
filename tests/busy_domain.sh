#!/usr/bin/env bash
# Two runs on one DDS domain must never mix (each used to take the other's frames): a second
# `cogmap run` on a domain where a run is going refuses with one line naming the domain, and
# the first run's outputs stay byte-identical to a run alone.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-51}"
DOMAIN=66
deploy_require_pipeline
deploy_tmpdir busy_domain
WORK="$DEPLOY_TMP"

deploy_log "reference: one run alone ($FRAMES frames)"
deploy_reference_run "$WORK/alone" "$FRAMES" "$DOMAIN"

deploy_log "the same run, and a second one started on the same domain while it goes"
run_args=(--dataset "$(deploy_clip)" --frames "$FRAMES" --domain "$DOMAIN"
  --config "$COGMAP_SOURCE_DIR/config/default.yaml" --no-report)
deploy_bg "$WORK/first.log" "$COGMAP_BIN_DIR/cogmap" run "${run_args[@]}" --out "$WORK/first"
first=$DEPLOY_PID
for _ in $(seq 300); do  # until the first run has started its regions
  [[ -e "$WORK/first/logs/player.log" ]] && break
  sleep 0.1
done
rc=0
"$COGMAP_BIN_DIR/cogmap" run "${run_args[@]}" --out "$WORK/second" > "$WORK/second.log" 2>&1 || rc=$?
[[ $rc -eq 2 ]] || deploy_fail "second run on a busy domain: exit $rc, expected 2: $(tail -3 "$WORK/second.log")"
grep -q "domain $DOMAIN is in use" "$WORK/second.log" ||
  deploy_fail "the refusal does not name the domain: $(tail -3 "$WORK/second.log")"
deploy_wait "$first" 300
[[ $DEPLOY_RC -eq 0 ]] || deploy_fail "the first run: exit $DEPLOY_RC: $(tail -3 "$WORK/first.log")"
for f in "${DEPLOY_OUTPUTS[@]}"; do
  cmp -s "$WORK/alone/$f" "$WORK/first/$f" || deploy_fail "$f of the first run differs from a run alone"
done
deploy_log "PASS: the second run refused ($(grep -m1 'in use' "$WORK/second.log")); the first is byte-identical"

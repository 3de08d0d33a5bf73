#!/usr/bin/env bash
# A default container's 64 MB /dev/shm: `cogmap run` must not die of SIGBUS (Fast DDS maps
# 8 MB shared-memory segments that such a tmpfs cannot back). In a private mount namespace
# with a 64 MB tmpfs on /dev/shm, the whole pipeline falls back to UDP on loopback, says so,
# and gives outputs byte-identical to a run with shared memory. Needs root; skips (77) otherwise.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-30}"
[[ $EUID -eq 0 ]] || deploy_skip "needs root (a private mount namespace with its own /dev/shm)"
command -v unshare > /dev/null || deploy_skip "unshare (util-linux) is not installed"
deploy_require_pipeline
deploy_tmpdir small_shm
WORK="$DEPLOY_TMP"

deploy_log "reference: cogmap run with this host's /dev/shm ($FRAMES frames)"
deploy_reference_run "$WORK/ref" "$FRAMES" 64

deploy_log "the same run with a 64 MB /dev/shm"
rc=0
unshare -m bash -c '
  mount -t tmpfs -o size=64m tmpfs /dev/shm || exit 90
  exec "$0/cogmap" run --dataset "$1" --frames "$2" --out "$3" --domain 65 \
    --config "$4/config/default.yaml" --no-report' \
  "$COGMAP_BIN_DIR" "$(deploy_clip)" "$FRAMES" "$WORK/small" "$COGMAP_SOURCE_DIR" \
  > "$WORK/small.log" 2>&1 || rc=$?
[[ $rc -ne 90 ]] || deploy_skip "cannot mount a tmpfs in a private namespace here"
[[ $rc -eq 0 ]] || { tail -n 5 "$WORK/small.log"; deploy_fail "run with 64 MB /dev/shm: exit $rc"; }
grep -q "too small for shared-memory transport" "$WORK"/small/logs/*.log ||
  deploy_fail "no region warned that it fell back from shared memory"
for f in "${DEPLOY_OUTPUTS[@]}"; do
  cmp -s "$WORK/ref/$f" "$WORK/small/$f" || deploy_fail "$f differs from the shared-memory run"
done
deploy_log "PASS: 64 MB /dev/shm falls back to UDP, outputs byte-identical"

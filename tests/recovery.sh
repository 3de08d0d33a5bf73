#!/usr/bin/env bash
# Crash recovery, one after another in one run of the real clip (recovery checkpoints every 10
# frames): `kill -9` of vo, SIGSTOP of localview as it restarts (before the launcher has heard
# from it) and of grid1 (stalls: named and killed after run.stall_timeout, here 3 s), SIGTERM of
# hd from outside, `kill -9` of the player, then of the launcher itself and `cogmap run --resume`.
# Each time the launcher names the process and restarts every process from the newest
# checkpoint; the five outputs are byte-identical to an uninterrupted run. Then a region killed
# three times ends a run, which keeps the map it built (map.pb of the newest common checkpoint).
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

DOMAIN="${COGMAP_DOMAIN:-69}"
FRAMES=51
deploy_require_pipeline
deploy_tmpdir recovery
WORK="$DEPLOY_TMP"

deploy_log "reference: $FRAMES frames, no death"
deploy_reference_run "$WORK/ref" "$FRAMES" "$DOMAIN"

sed -e 's/^  checkpoint_every: .*/  checkpoint_every: 10/' -e 's/^  stall_timeout: [0-9.]*/  stall_timeout: 3.0/' \
  "$COGMAP_SOURCE_DIR/config/default.yaml" > "$WORK/config.yaml"
[[ "$(grep -cE '^  (checkpoint_every: 10|stall_timeout: 3.0)' "$WORK/config.yaml")" -eq 2 ]] ||
  deploy_fail "no run.checkpoint_every or run.stall_timeout to set"
# --out that cannot be written: one line, exit 2, before anything runs.
touch "$WORK/file"
rc=0
"$COGMAP_BIN_DIR/cogmap" run --dataset "$(deploy_clip)" --out "$WORK/file/out" --domain "$DOMAIN" \
  --config "$WORK/config.yaml" --no-report > "$WORK/bad_out.log" 2>&1 || rc=$?
[[ $rc -eq 2 ]] && grep -q "cogmap run: --out: cannot write to $WORK/file/out: Not a directory" \
  "$WORK/bad_out.log" || deploy_fail "unwritable --out: exit $rc, $(tail -2 "$WORK/bad_out.log")"
# An earlier run's files in --out are removed before the run starts.
mkdir -p "$WORK/run/report" "$WORK/run/state/recovery"
echo stale | tee "$WORK/run/map.pb" "$WORK/run/metrics.json" "$WORK/run/report/old.png" \
  "$WORK/run/state/recovery/expmap.19.ckpt" > /dev/null
"$COGMAP_BIN_DIR/cogmap" run --dataset "$(deploy_clip)" --frames "$FRAMES" --out "$WORK/run" \
  --domain "$DOMAIN" --config "$WORK/config.yaml" --no-report > "$WORK/run.log" 2>&1 &
RUN=$!
# (SIGINT: the launcher stops its processes; a launcher killed outright would leave them.)
deploy_on_exit "kill -INT $RUN 2> /dev/null; wait $RUN 2> /dev/null || true"

# kill_after FRAME NAME SIGNAL: once the experience map has a checkpoint after FRAME, signal NAME.
kill_after() {
  local pid
  deploy_wait_checkpoint "$WORK/run" "$1" "$RUN"
  pid="$(pgrep -P "$RUN" -f -- "--name $2( |$)" | head -1)"
  [[ -n "$pid" ]] || deploy_fail "no process $2 under the launcher"
  deploy_log "kill -$3 $2 (pid $pid) after frame $1"
  kill -"$3" "$pid"
}
# stop_restarted NAME OLD_PID: SIGSTOP of NAME's next instance as soon as it exists, before the
# launcher has heard from it (it discovers a restarted process seconds after it starts): it must
# be named stalled all the same (it was not, and the run timed out, in 2 of 5 runs of this test).
stop_restarted() {
  local old="$2" new deadline=$((SECONDS + 60))
  until new="$(pgrep -P "$RUN" -f -- "--name $1( |$)" | head -1)" && [[ -n "$new" && "$new" != "$old" ]]; do
    kill -0 "$RUN" 2> /dev/null || deploy_fail "the run ended before $1 was restarted"
    ((SECONDS < deadline)) || deploy_fail "$1 not restarted in 60 s"
    sleep 0.01
  done
  deploy_log "kill -STOP $1 (pid $new) as it starts"
  kill -STOP "$new"
}
deploy_wait_checkpoint "$WORK/run" 9 "$RUN"
localview="$(pgrep -P "$RUN" -f -- "--name localview( |$)" | head -1)"
kill_after 9 vo KILL
stop_restarted localview "$localview"
kill_after 19 grid1 STOP
kill_after 29 hd TERM
kill_after 39 player KILL
# The launcher itself killed: its processes die with it, and `cogmap run --resume` continues the
# run from the newest checkpoint of every region.
deploy_wait_checkpoint "$WORK/run" 49 "$RUN"
deploy_log "kill -KILL the launcher (pid $RUN) after frame 49"
kill -KILL "$RUN"
rc=0
wait "$RUN" || rc=$?
[[ $rc -eq 137 ]] || deploy_fail "the launcher was not killed (exit $rc): the run ended first"
for ((i = 0; i < 100; i++)); do
  left="$(pgrep -f -- "--state-dir $WORK/run/state" || true)"
  [[ -z "$left" ]] && break
  sleep 0.1
done
[[ -z "$left" ]] || deploy_fail "processes of the killed launcher still run: $left"
rc=0
"$COGMAP_BIN_DIR/cogmap" run --resume "$WORK/run" > "$WORK/resume.log" 2>&1 || rc=$?
[[ $rc -eq 0 ]] || deploy_fail "--resume: exit $rc: $(tail -5 "$WORK/resume.log")"
# (From 49 or 39: bvc, which nothing waits for, may not have its checkpoint of 49 yet.)
grep -qE "cogmap: resuming every process from the checkpoint after frame (39|49)$" \
  "$WORK/resume.log" || deploy_fail "--resume: $(grep cogmap "$WORK/resume.log")"
[[ "$(grep -c 'restarting every process from' "$WORK/run.log")" -eq 5 ]] ||
  deploy_fail "not five restarts: $(grep cogmap: "$WORK/run.log")"
for p in localview grid1; do
  grep -q "process '$p' stalled: no Health for [0-9]* s, killed" "$WORK/run.log" ||
    deploy_fail "the stall of $p is not named: $(grep cogmap: "$WORK/run.log")"
done
grep -q "process 'hd' was stopped by a signal from outside" "$WORK/run.log" ||
  deploy_fail "the stop of hd is not named: $(grep cogmap: "$WORK/run.log")"
for f in "${DEPLOY_OUTPUTS[@]}"; do
  cmp -s "$WORK/ref/$f" "$WORK/run/$f" || deploy_fail "$f differs from the uninterrupted run"
done
[[ ! -e "$WORK/run/metrics.json" && ! -e "$WORK/run/report/old.png" ]] &&
  ! grep -q stale "$WORK/run/map.pb" || deploy_fail "the earlier run's files are still in --out"
grep 'cogmap: recovered' "$WORK/run.log" || true
deploy_log "vo killed, localview stalled as it started, grid1 stalled, hd stopped, the player and" \
  "the launcher killed (then --resume): the five outputs byte-identical"

# A process that keeps dying ends the run, and the map built so far is kept: map.pb of every
# region's state at the newest frame all have a checkpoint of.
"$COGMAP_BIN_DIR/cogmap" run --dataset "$(deploy_clip)" --frames 40 --out "$WORK/dying" \
  --domain "$DOMAIN" --config "$WORK/config.yaml" --no-report > "$WORK/dying.log" 2>&1 &
RUN=$!
deploy_on_exit "kill -INT $RUN 2> /dev/null; wait $RUN 2> /dev/null || true"
for frame in 9 19 29; do
  deploy_wait_checkpoint "$WORK/dying" "$frame" "$RUN"
  pid="$(pgrep -P "$RUN" -f -- "--name dg( |$)" | head -1)"
  [[ -n "$pid" ]] || deploy_fail "no process dg under the launcher"
  kill -KILL "$pid"
  # (The next kill is of the instance started after this death.)
  while [[ "$(pgrep -P "$RUN" -f -- "--name dg( |$)" | head -1)" == "$pid" ]]; do sleep 0.05; done
done
rc=0
wait "$RUN" || rc=$?
[[ $rc -eq 1 ]] && grep -q "process 'dg' was killed by signal 9 .*it died 3 times" "$WORK/dying.log" ||
  deploy_fail "three deaths of dg: exit $rc, $(grep 'cogmap' "$WORK/dying.log" | tail -3)"
grep -q "map.pb holds the map after frame [0-9]*" "$WORK/dying.log" ||
  deploy_fail "no map.pb after the third death: $(tail -3 "$WORK/dying.log")"
info="$("$COGMAP_BIN_DIR/cogmap-mapfile" --info "$WORK/dying/map.pb")"
for part in dg expmap hd grid0 localview; do
  grep -q " $part [0-9]* B" <<< "$info" || deploy_fail "map.pb has no $part part: $info"
done
grep -q "after frame [0-9]* (the run stopped early)" <<< "$info" || deploy_fail "map.pb note: $info"
deploy_log "PASS: $(grep -o 'map.pb holds the map after frame [0-9]*' "$WORK/dying.log") after dg's third death"

#!/usr/bin/env bash
# DDS Security (deploy/security/make_certs.sh): a secured player -> secured frame_sink run
# delivers every frame intact; a participant without credentials (plain profile) can neither
# read the frames nor inject its own; one with credentials from another CA neither; and an
# authenticated region may not publish a topic its permissions do not grant.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-10}"
deploy_require_bins "$PLAYER" "$SINK"
command -v openssl > /dev/null || deploy_skip "openssl is not installed"
CLIP="$(deploy_clip)"
deploy_tmpdir security
WORK="$DEPLOY_TMP"
T0=$SECONDS
PLAIN="$COGMAP_SOURCE_DIR/deploy/dds/profiles.xml"
SEC="$WORK/sec"

deploy_log "make_certs.sh (twice: idempotent)"
"$COGMAP_SOURCE_DIR/deploy/security/make_certs.sh" "$SEC" --regions "player sink" > "$WORK/certs1.log"
sums() { (cd "$SEC" && find . -type f | sort | xargs sha256sum); }
before="$(sums)"
"$COGMAP_SOURCE_DIR/deploy/security/make_certs.sh" "$SEC" --regions "player sink" > "$WORK/certs2.log"
[[ "$(sums)" == "$before" ]] || deploy_fail "second make_certs.sh run changed the material"
openssl verify -CAfile "$SEC/ca.pem" "$SEC/player/cert.pem" "$SEC/sink/cert.pem" > /dev/null
for f in governance player/permissions sink/permissions; do
  openssl smime -verify -in "$SEC/$f.p7s" -CAfile "$SEC/ca.pem" -out /dev/null 2> /dev/null ||
    deploy_fail "$f.p7s: bad signature"
done
# Credentials of an outsider: a valid-looking identity and permissions, but from another CA.
"$COGMAP_SOURCE_DIR/deploy/security/make_certs.sh" "$WORK/rogue" --regions "player sink" > /dev/null

sink_with() {  # sink_with PROFILE DOMAIN OUT_PREFIX [args]: background frame_sink; sets DEPLOY_PID
  local profile="$1" domain="$2" out="$3"; shift 3
  deploy_bg "$out.log" env FASTRTPS_DEFAULT_PROFILES_FILE="$profile" "$SINK" --domain "$domain" \
    --out "$out.txt" "$@"
}
player_with() {  # player_with PROFILE DOMAIN LOG [args]: foreground player; sets DEPLOY_RC
  local profile="$1" domain="$2" log="$3"; shift 3
  DEPLOY_RC=0
  FASTRTPS_DEFAULT_PROFILES_FILE="$profile" "$PLAYER" --dataset "$CLIP" --domain "$domain" \
    --frames "$FRAMES" "$@" > "$log" 2>&1 || DEPLOY_RC=$?
}
lines() { if [[ -f "$1" ]]; then wc -l < "$1"; else echo 0; fi; }

deploy_log "reference: plain player and sink"
deploy_local_run "$WORK/plain" 64 "$FRAMES"

deploy_log "secured run, with an eavesdropper without credentials and one with a rogue CA's"
sink_with "$SEC/sink/profiles.xml" 65 "$WORK/secure_sink"
secure_sink=$DEPLOY_PID
sink_with "$PLAIN" 65 "$WORK/eavesdropper"
eavesdropper=$DEPLOY_PID
sink_with "$WORK/rogue/sink/profiles.xml" 65 "$WORK/rogue_eavesdropper"
rogue_eavesdropper=$DEPLOY_PID
t=$SECONDS
player_with "$SEC/player/profiles.xml" 65 "$WORK/secure_player.log" --startup-timeout 30
[[ "$DEPLOY_RC" == 0 ]] || deploy_fail "secured player exited $DEPLOY_RC: $(tail -n3 "$WORK/secure_player.log")"
deploy_wait "$secure_sink" 20
[[ "$DEPLOY_RC" == 0 ]] || deploy_fail "secured sink exited $DEPLOY_RC: $(tail -n3 "$WORK/secure_sink.log")"
deploy_check_frames "$WORK/secure_sink.txt" "$WORK/plain/frames.txt" "$FRAMES"
deploy_log "secured run: $FRAMES frames identical to the plain run ($((SECONDS - t)) s)"
sleep 1
for e in eavesdropper rogue_eavesdropper; do
  n=$(lines "$WORK/$e.txt")
  [[ "$n" == 0 ]] || deploy_fail "$e received $n frames of the secured run"
done
deploy_kill "$eavesdropper"
deploy_kill "$rogue_eavesdropper"
deploy_log "eavesdroppers (no credentials / rogue CA) received nothing"

deploy_log "injection: plain and rogue players publish frames; a plain control sink sees them"
sink_with "$SEC/sink/profiles.xml" 66 "$WORK/target_sink"
target_sink=$DEPLOY_PID
sink_with "$PLAIN" 66 "$WORK/control_sink"
control_sink=$DEPLOY_PID
player_with "$PLAIN" 66 "$WORK/plain_injector.log" --startup-timeout 30
[[ "$DEPLOY_RC" == 0 ]] || deploy_fail "plain injector exited $DEPLOY_RC: $(tail -n3 "$WORK/plain_injector.log")"
deploy_wait "$control_sink" 20
deploy_check_frames "$WORK/control_sink.txt" "$WORK/plain/frames.txt" "$FRAMES"
# The rogue player has no other subscriber: it must not find the secured sink at all.
player_with "$WORK/rogue/player/profiles.xml" 66 "$WORK/rogue_injector.log" --startup-timeout 5
[[ "$DEPLOY_RC" == 2 ]] && grep -q "no subscriber" "$WORK/rogue_injector.log" ||
  deploy_fail "rogue injector: exit $DEPLOY_RC, want 'no subscriber': $(tail -n3 "$WORK/rogue_injector.log")"
n=$(lines "$WORK/target_sink.txt")
[[ "$n" == 0 ]] || deploy_fail "the secured sink accepted $n injected frames"
deploy_kill "$target_sink"
deploy_log "injected frames reached the plain control sink only, not the secured sink"

deploy_log "access control: the sink's identity may not publish frames"
player_with "$SEC/sink/profiles.xml" 67 "$WORK/impostor.log" --startup-timeout 3 --wait-subscribers 0
[[ "$DEPLOY_RC" != 0 ]] || deploy_fail "a player with the sink's identity could publish frames"
grep -q "cogmap/frames/stereo" "$WORK/impostor.log" ||
  deploy_fail "impostor failed for another reason: $(tail -n3 "$WORK/impostor.log")"
deploy_log "denied: $(grep -m1 -o 'cannot create.*' "$WORK/impostor.log" || tail -n1 "$WORK/impostor.log")"

deploy_log "passed in $((SECONDS - T0)) s"

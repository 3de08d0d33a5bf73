#!/usr/bin/env bash
# DDS Security with the real regions: every region runs with its own identity and permissions
# (deploy/security/make_certs.sh, default region list) and the outputs equal a plain run's; the
# permissions are tight enough to run and loose enough to not block the pipeline. A neural-state
# topic (cogmap/hd/state) can be read by the "echo" identity, but not without credentials.
#
# Opt-in (COGMAP_SECURITY_PIPELINE_TEST=1): with Fast DDS 2.9.1 (Debian 12) about one secured run
# in three or four on this loaded 2-core machine loses the match of one reader/writer pair among
# the ten secured participants (a region never gets frame 0, or never gets the player's "end").
# Measured here, 10 frames, 4 runs each: this governance 3/4 (and 1/4 with the regions started
# 0.5 s apart); without RTPS/metadata protection 2/4; without those and discovery/liveliness
# protection 3/4; without those and data encryption 2/4; UDP-only base profile 3/4; the same
# pipeline without security 4/4. The two-participant security
# properties are tested every time by tests/deploy_security.sh.
# 2026-12-18, with every region ready only once its readers matched their writers (the player
# waits for that, --wait-regions): the lost match is named by the region that waits for it, e.g.
# "expmap: not ready after 5 s: no writer matched yet for cogmap/vo/odometry (0 of 1)" while hd
# and the grids had matched vo's writer; new readers every 5 s never matched either (the pair of
# participants failed, not the endpoint). Passed 2 of 6 such runs (the others: 2 unmatched, one
# region matched but never given frame 0, one vo segfault at exit); 2 more failed on the run
# partition (echo subscribes to "*") until make_certs.sh allowed every partition.
# 2026-12-18, later: the region's warning now lists the participants it discovered and marks
# those whose DDS Security handshake never completed (libs/transport PeerWatch): the failing pair
# is one of participant authentication, not of endpoints: "expmap: not ready after 5 s: no
# writer matched yet for cogmap/vo/odometry (0 of 1); participants seen: ..., player, vo (not
# authenticated)" 60 s later, while every other pair authenticated. Fast DDS 2.9.1 has no
# handshake retry settings (dds.sec.auth.builtin.PKI-DH.max_handshake_requests and the resend
# periods came in later releases). With 100 ms heartbeats: 4 of 8, then 2 of 5 runs passed.
# Next session, with rtps_protection_kind NONE (deploy/security/make_certs.sh): 2 of 4, during a
# clang-tidy run ("region(s) not running after 60 s: grid1, expmap", then "grid2, bvc").
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

[[ "${COGMAP_SECURITY_PIPELINE_TEST:-0}" == 1 ]] ||
  deploy_skip "secured whole-pipeline run is opt-in (COGMAP_SECURITY_PIPELINE_TEST=1): Fast DDS 2.9.1 loses a secured match in ~1 of 3 runs under load"

FRAMES="${COGMAP_DEPLOY_FRAMES:-20}"
DOMAIN="${COGMAP_DOMAIN:-73}"
command -v openssl > /dev/null || deploy_skip "openssl is not installed"
deploy_require_pipeline
deploy_tmpdir security_pipeline
WORK="$DEPLOY_TMP"
SEC="$WORK/sec"
T0=$SECONDS

"$COGMAP_SOURCE_DIR/deploy/security/make_certs.sh" "$SEC" > "$WORK/certs.log"
deploy_profile_of() { echo "$SEC/$1/profiles.xml"; }

deploy_log "reference: plain cogmap run ($FRAMES frames)"
deploy_reference_run "$WORK/plain" "$FRAMES" "$DOMAIN"

deploy_log "secured pipeline, with a plain and a credentialed observer of cogmap/hd/state"
ECHO_EXE="$COGMAP_BIN_DIR/cogmap"
deploy_bg "$WORK/plain_echo.txt" env FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles.xml" \
  "$ECHO_EXE" echo cogmap/hd/state --json --domain "$DOMAIN" --count 1 --timeout 60
plain_echo=$DEPLOY_PID
deploy_bg "$WORK/secure_echo.txt" env FASTRTPS_DEFAULT_PROFILES_FILE="$SEC/echo/profiles.xml" \
  "$ECHO_EXE" echo cogmap/hd/state --json --domain "$DOMAIN" --count 1 --timeout 60
secure_echo=$DEPLOY_PID
deploy_pipeline secured "$WORK/secured" "$DOMAIN" "$FRAMES" "$WORK/plain"
deploy_wait "$secure_echo" 10
[[ "$DEPLOY_RC" == 0 ]] && grep -q '"topic"' "$WORK/secure_echo.txt" ||
  deploy_fail "the echo identity could not read cogmap/hd/state: $(tail -n 3 "$WORK/secure_echo.txt")"
grep -q '"topic"' "$WORK/plain_echo.txt" && deploy_fail "a participant without credentials read cogmap/hd/state"
deploy_kill "$plain_echo"
deploy_log "cogmap/hd/state: read by the echo identity, not by a participant without credentials"
deploy_log "passed in $((SECONDS - T0)) s"

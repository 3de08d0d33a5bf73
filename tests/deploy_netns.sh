#!/usr/bin/env bash
# Several machines: the player and a consumer on different "hosts" (network namespaces on one
# bridge, DDS over UDPv4 only) must give the same frames (all of them, same CRCs) as on one host,
# (a) on one LAN, discovering each other by multicast, (b) in three subnets joined by a router
# that does not forward multicast, through a `fastdds discovery` server on the third host. Needs root (ip netns); skips (77) otherwise.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-20}"
deploy_require_netns
deploy_require_bins "$PLAYER" "$SINK"
command -v fastdds > /dev/null || deploy_skip "fastdds (package fastdds-tools) is not installed"
CLIP="$(deploy_clip)"
deploy_tmpdir netns
WORK="$DEPLOY_TMP"
PREFIX="cogmap-$$"
T0=$SECONDS

deploy_log "reference: player and sink on this host ($FRAMES frames)"
deploy_local_run "$WORK/local" 60 "$FRAMES"

# run_split VARIANT DOMAIN: player on h1, sink on h2; compares with the reference.
run_split() {
  local variant="$1" domain="$2" out="$WORK/$1" rx0 rx1
  mkdir -p "$out"
  rx0=$(deploy_rx_bytes "$PREFIX-h2")
  deploy_bg "$out/sink.log" ip netns exec "$PREFIX-h2" "$SINK" --domain "$domain" \
    --out "$out/frames.txt"
  local sink=$DEPLOY_PID
  deploy_bg "$out/player.log" ip netns exec "$PREFIX-h1" "$PLAYER" --dataset "$CLIP" \
    --domain "$domain" --frames "$FRAMES" --startup-timeout 30
  local player=$DEPLOY_PID
  deploy_wait "$player" 60
  [[ "$DEPLOY_RC" == 0 ]] || deploy_fail "$variant: player exited $DEPLOY_RC: $(tail -3 "$out/player.log")"
  deploy_wait "$sink" 20
  [[ "$DEPLOY_RC" == 0 ]] || deploy_fail "$variant: sink exited $DEPLOY_RC: $(tail -3 "$out/sink.log")"
  deploy_check_frames "$out/frames.txt" "$WORK/local/frames.txt" "$FRAMES"
  rx1=$(deploy_rx_bytes "$PREFIX-h2")
  # Each frame is two 1226x370 images: the pixels must have crossed the LAN (not /dev/shm).
  local min=$((FRAMES * 1226 * 370 * 2))
  (( rx1 - rx0 >= min )) || deploy_fail "$variant: only $((rx1 - rx0)) bytes reached h2's eth0 (want >= $min)"
  deploy_log "$variant: $FRAMES frames identical to the one-host run, $(((rx1 - rx0) / 1000000)) MB over the LAN"
}

deploy_log "(a) multicast discovery, UDPv4 only (deploy/dds/profiles_udp.xml)"
deploy_mark
deploy_lan_up "$PREFIX" 2
export FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles_udp.xml"
run_split multicast 61
deploy_cleanup "$DEPLOY_MARK"

deploy_log "(b) hosts in three subnets behind a router (no multicast): discovery server on h3"
deploy_mark
deploy_routed_up "$PREFIX" 3
# Control: across the router, the multicast-discovery profile must not find the sink.
deploy_bg "$WORK/nomcast_sink.log" env FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles_udp.xml" \
  ip netns exec "$PREFIX-h2" "$SINK" --domain 62 --out "$WORK/nomcast_frames.txt"
NOMCAST_SINK=$DEPLOY_PID
rc=0
FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles_udp.xml" ip netns exec "$PREFIX-h1" \
  "$PLAYER" --dataset "$CLIP" --domain 62 --frames 2 --startup-timeout 4 > "$WORK/nomcast_player.log" 2>&1 || rc=$?
[[ "$rc" == 2 ]] && grep -q "no subscriber" "$WORK/nomcast_player.log" ||
  deploy_fail "control: player found the sink without multicast or server (rc $rc): $(tail -2 "$WORK/nomcast_player.log")"
deploy_kill "$NOMCAST_SINK"
deploy_log "control: without the server the hosts do not discover each other across the router"
SERVER="$(deploy_host_ip 3):11811"
"$COGMAP_SOURCE_DIR/deploy/dds/make_profiles.sh" --discovery-server "$SERVER" --out "$WORK/dds" > /dev/null
export FASTRTPS_DEFAULT_PROFILES_FILE="$WORK/dds/profiles_discovery_client.xml"
deploy_bg "$WORK/server.log" ip netns exec "$PREFIX-h3" fastdds discovery -i 0 -l "$(deploy_host_ip 3)" -p 11811
sleep 1
kill -0 "$DEPLOY_PID" || deploy_fail "discovery server did not start: $(cat "$WORK/server.log")"
run_split discovery_server 62
deploy_cleanup "$DEPLOY_MARK"

deploy_log "passed in $((SECONDS - T0)) s"

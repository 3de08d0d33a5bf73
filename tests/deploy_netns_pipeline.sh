#!/usr/bin/env bash
# Several machines, the whole pipeline: the regions split over three "hosts" (network
# namespaces; DDS over UDPv4 only) — h1: player, vo, localview; h2: hd, grid0..2 (the
# networks); h3: dg, bvc, expmap — give byte-identical outputs to `cogmap run` on one host,
# (a) with multicast discovery on one LAN, (b) in three subnets behind a router (no multicast)
# through a `fastdds discovery` server on h3. Needs root; skips (77) otherwise.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-20}"
deploy_require_netns
command -v fastdds > /dev/null || deploy_skip "fastdds (package fastdds-tools) is not installed"
deploy_require_pipeline
deploy_tmpdir netns_pipeline
WORK="$DEPLOY_TMP"
PREFIX="cogmap-$$"
T0=$SECONDS

deploy_three_hosts

deploy_log "reference: cogmap run on this host ($FRAMES frames)"
deploy_reference_run "$WORK/local" "$FRAMES" 60

deploy_log "(a) one LAN, multicast discovery (deploy/dds/profiles_udp.xml)"
deploy_mark
deploy_lan_up "$PREFIX" 3
export FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles_udp.xml"
deploy_pipeline multicast "$WORK/multicast" 61 "$FRAMES" "$WORK/local"
deploy_cleanup "$DEPLOY_MARK"

deploy_log "(b) three subnets behind a router, discovery server on h3"
deploy_mark
deploy_routed_up "$PREFIX" 3
SERVER="$(deploy_host_ip 3):11811"
"$COGMAP_SOURCE_DIR/deploy/dds/make_profiles.sh" --discovery-server "$SERVER" --out "$WORK/dds" > /dev/null
export FASTRTPS_DEFAULT_PROFILES_FILE="$WORK/dds/profiles_discovery_client.xml"
deploy_bg "$WORK/server.log" ip netns exec "$PREFIX-h3" fastdds discovery -i 0 -l "$(deploy_host_ip 3)" -p 11811
sleep 1
kill -0 "$DEPLOY_PID" || deploy_fail "discovery server did not start: $(cat "$WORK/server.log")"
deploy_pipeline discovery_server "$WORK/discovery_server" 62 "$FRAMES" "$WORK/local"
deploy_cleanup "$DEPLOY_MARK"

deploy_log "passed in $((SECONDS - T0)) s"

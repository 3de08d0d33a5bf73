#!/usr/bin/env bash
# Faults between hosts: the whole pipeline over three "hosts" on one LAN (network namespaces,
# DDS over UDPv4 only; h1: player, vo, localview; h2: hd, grid0..2; h3: dg, bvc, expmap), in
# lockstep, on the whole clip:
#   (a) the link of h2 is cut for 10 s mid-run (its switch port down after frame 9);
#   (b) every host drops 5 % of the UDP packets it sends, with jitter where the kernel has
#       netem (`tc qdisc ... netem loss 5% delay 10ms 5ms`); without sch_netem the loss is
#       made with nftables (`numgen random mod 100 < 5 drop`) and there is no jitter.
# Both must give outputs byte-identical to `cogmap run` on one host. Needs root, ip, and tc with
# netem or nft; skips (77) otherwise. (b) passed 1 of 2 runs at 1.1 frames/s until the writers'
# heartbeat period went from Fast DDS's 3 s to 100 ms (deploy/dds/profiles.xml: a lost fragment
# waited for the next heartbeat) and the player waited for its END_OF_STREAM to be acknowledged
# (it exited 300 ms after writing it; a grid whose copy was lost never stopped): then 5 of 5 at
# 13 frames/s, 7-9 s for the 51 frames.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

FRAMES="${COGMAP_DEPLOY_FRAMES:-51}"
CUT_S="${COGMAP_CUT_SECONDS:-10}"
DOMAIN="${COGMAP_DOMAIN:-63}"
deploy_require_netns
deploy_require_pipeline
deploy_tmpdir netns_faults
WORK="$DEPLOY_TMP"
PREFIX="cogmap-$$"
T0=$SECONDS

deploy_three_hosts

# loss_on HOST: 5 % of what HOST sends is lost (and delayed 10 +- 5 ms with netem).
LOSS_HOW=""
loss_on() {
  local err
  if err="$(ip netns exec "$1" tc qdisc add dev eth0 root netem loss 5% delay 10ms 5ms 2>&1)"; then
    LOSS_HOW="netem: loss 5%, delay 10 ms +- 5 ms"
  elif command -v nft > /dev/null; then
    ip netns exec "$1" nft add table inet cogmap_faults
    ip netns exec "$1" nft add chain inet cogmap_faults out '{ type filter hook output priority 0; }'
    ip netns exec "$1" nft add rule inet cogmap_faults out meta l4proto udp numgen random mod 100 '<' 5 counter drop
    LOSS_HOW="nftables: 5% of UDP dropped, no jitter (tc netem: ${err//$'\n'/ })"
  else
    deploy_skip "no packet loss possible: tc netem: $err; nft (package nftables) is not installed"
  fi
}
dropped_on() {  # packets dropped by the nftables rule of HOST (empty with netem)
  ip netns exec "$1" nft list table inet cogmap_faults 2> /dev/null |
    sed -nE 's/.*counter packets ([0-9]+).*/\1/p'
}

deploy_log "reference: cogmap run on this host ($FRAMES frames)"
deploy_reference_run "$WORK/local" "$FRAMES" "$DOMAIN"

deploy_log "(a) the link of h2 (hd, grids) is cut for $CUT_S s after frame 9"
deploy_mark
deploy_lan_up "$PREFIX" 3
export FASTRTPS_DEFAULT_PROFILES_FILE="$COGMAP_SOURCE_DIR/deploy/dds/profiles_udp.xml"
DEPLOY_REGION_ARGS=(--checkpoint-every 5)
# The cutter: waits for the checkpoint after frame 9, cuts, waits, restores; writes what it saw.
(
  ckpt="$WORK/cut/state/recovery/expmap.9.ckpt" deadline=$((SECONDS + 120))
  until [[ -e "$ckpt" ]]; do
    ((SECONDS < deadline)) || { echo "no checkpoint after frame 9" > "$WORK/cut.txt"; exit 0; }
    sleep 0.05
  done
  ip -n "$PREFIX-sw" link set p2 down
  sleep "$CUT_S"
  last="$(find "$WORK/cut/state/recovery" -name 'expmap.*.ckpt' | sed -E 's/.*expmap\.([0-9]+)\.ckpt/\1/' | sort -n | tail -1)"
  ip -n "$PREFIX-sw" link set p2 up
  echo "cut after frame 9 for $CUT_S s; newest checkpoint at the end of the cut: frame $last" > "$WORK/cut.txt"
) &
cutter=$!
deploy_on_exit "kill $cutter 2> /dev/null || true"
deploy_pipeline link_cut "$WORK/cut" "$DOMAIN" "$FRAMES" "$WORK/local"
wait "$cutter" || true
cat "$WORK/cut.txt"
grep -q "^cut after frame 9" "$WORK/cut.txt" || deploy_fail "the link was not cut: $(cat "$WORK/cut.txt")"
# Mid-run: the pipeline stood still during the cut (at most the frames in flight went on).
last="$(sed -nE 's/.*frame ([0-9]+)$/\1/p' "$WORK/cut.txt")"
((last < FRAMES - 1)) || deploy_fail "the run had ended before the link came back"
deploy_cleanup "$DEPLOY_MARK"

deploy_log "(b) 5 % loss on every host, the whole clip"
deploy_mark
deploy_lan_up "$PREFIX" 3
for h in 1 2 3; do loss_on "$PREFIX-h$h"; done
deploy_log "loss by $LOSS_HOW"
# shellcheck disable=SC2034  # read by deploy_pipeline
DEPLOY_REGION_ARGS=()
deploy_pipeline loss "$WORK/loss" "$DOMAIN" "$FRAMES" "$WORK/local"
[[ "$LOSS_HOW" == netem* ]] ||
  deploy_log "UDP packets dropped: h1 $(dropped_on "$PREFIX-h1"), h2 $(dropped_on "$PREFIX-h2"), h3 $(dropped_on "$PREFIX-h3")"
deploy_cleanup "$DEPLOY_MARK"

deploy_log "passed in $((SECONDS - T0)) s"

# shellcheck shell=bash
# Shared helpers of the deployment tests (tests/deploy_*.sh). Source it; needs bash.
# Exit code 77 = skipped (ctest SKIP_RETURN_CODE).

DEPLOY_SKIP=77
: "${COGMAP_SOURCE_DIR:=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
: "${COGMAP_BIN_DIR:=$COGMAP_SOURCE_DIR/build/bin}"
: "${COGMAP_SHARED_DATA:=$COGMAP_SOURCE_DIR/../shared/data}"
COGMAP_TEST_BIN_DIR="$COGMAP_BIN_DIR/../tests"
PLAYER="$COGMAP_BIN_DIR/cogmap-player"
SINK="$COGMAP_TEST_BIN_DIR/frame_sink"

deploy_log() { echo "[$(date +%H:%M:%S)] $*"; }
deploy_fail() { echo "FAIL: $*" >&2; exit 1; }
deploy_skip() { echo "SKIP: $*"; exit "$DEPLOY_SKIP"; }

# The real clip every deployment test plays (first frames of KITTI_sequence_1).
deploy_clip() {
  local clip="$COGMAP_SHARED_DATA/kitti/images/KITTI_sequence_1"
  [[ -d "$clip" ]] || deploy_skip "shared data absent: $clip"
  echo "$clip"
}

deploy_require_bins() {
  local b
  for b in "$@"; do [[ -x "$b" ]] || deploy_fail "$b not built"; done
}

# Temporary folder removed at exit (with everything else registered in DEPLOY_CLEANUP).
DEPLOY_CLEANUP=()
# deploy_cleanup [MARK]: undoes (in reverse) what was registered since MARK (default: all).
deploy_cleanup() {
  # (Distinctive names: the eval'd actions run in this scope and may use i, mark, ...)
  local _cleanup_mark="${1:-0}" _cleanup_i
  for ((_cleanup_i = ${#DEPLOY_CLEANUP[@]} - 1; _cleanup_i >= _cleanup_mark; _cleanup_i--)); do
    eval "${DEPLOY_CLEANUP[$_cleanup_i]}" || true
  done
  # Always a suffix is removed: the list stays dense, so marks stay valid.
  DEPLOY_CLEANUP=("${DEPLOY_CLEANUP[@]:0:_cleanup_mark}")
}
# shellcheck disable=SC2034  # read by the tests
deploy_mark() { DEPLOY_MARK=${#DEPLOY_CLEANUP[@]}; }
trap 'deploy_cleanup 0' EXIT
trap 'exit 130' INT TERM
deploy_on_exit() { DEPLOY_CLEANUP+=("$1"); }

# deploy_tmpdir NAME: sets DEPLOY_TMP (removed at exit unless COGMAP_KEEP_TMP is set).
deploy_tmpdir() {
  DEPLOY_TMP="$(mktemp -d "/tmp/cogmap_$1.XXXXXX")"
  [[ -n "${COGMAP_KEEP_TMP:-}" ]] || deploy_on_exit "rm -rf '$DEPLOY_TMP'"
}

# Background processes started by deploy_bg are killed at exit (by pid, never by name).
deploy_bg() {  # deploy_bg LOG CMD... ; sets DEPLOY_PID
  local log="$1"; shift
  "$@" > "$log" 2>&1 &
  DEPLOY_PID=$!
  deploy_on_exit "deploy_kill $DEPLOY_PID"
}
declare -A DEPLOY_REAPED=()
deploy_kill() {  # only a child of ours that was not reaped yet (its pid cannot be reused)
  [[ -n "${DEPLOY_REAPED[$1]:-}" ]] && return 0
  kill -9 "$1" 2> /dev/null || true
  wait "$1" 2> /dev/null || true
  DEPLOY_REAPED[$1]=1
}

# deploy_wait PID TIMEOUT_S: sets DEPLOY_RC to the exit code of PID, or 124 after the timeout.
# (Not in $(...): a subshell cannot wait for our children.)
deploy_wait() {
  local pid="$1" deadline=$((SECONDS + $2))
  DEPLOY_RC=0
  while kill -0 "$pid" 2> /dev/null && [[ "$(ps -o stat= -p "$pid")" != Z* ]]; do
    if ((SECONDS >= deadline)); then DEPLOY_RC=124; return; fi
    sleep 0.1
  done
  wait "$pid" || DEPLOY_RC=$?
  DEPLOY_REAPED[$pid]=1
}

# deploy_wait_checkpoint OUT FRAME PID: waits (at most 120 s) until the experience map of the
# `cogmap run` PID writing OUT has a recovery checkpoint after FRAME; fails if the run ends first.
deploy_wait_checkpoint() {
  local ckpt="$1/state/recovery/expmap.$2.ckpt" deadline=$((SECONDS + 120))
  until [[ -e "$ckpt" ]]; do
    kill -0 "$3" 2> /dev/null || deploy_fail "the run ended before frame $2: $(tail -3 "$1.log")"
    ((SECONDS < deadline)) || deploy_fail "no checkpoint after frame $2 in 120 s"
    sleep 0.05
  done
}

# ---- network namespaces: a LAN of hosts h1..hN on one bridge ("switch" namespace) ----

deploy_require_netns() {
  [[ "$(id -u)" == 0 ]] || deploy_skip "needs root to create network namespaces (uid $(id -u))"
  command -v ip > /dev/null || deploy_skip "iproute2 ('ip') is not installed"
  local probe="cogmap-probe-$$"
  ip netns add "$probe" 2> /dev/null || deploy_skip "'ip netns add' is not permitted here"
  ip netns del "$probe"
}

# deploy_lan_up PREFIX N: one subnet, hosts PREFIX-h1..hN on a bridge in namespace PREFIX-sw;
# host i has eth0 = 10.60.0.i/24 and multicast (DDS's default discovery works).
deploy_lan_up() {
  local prefix="$1" n="$2" i h sw="$1-sw"
  DEPLOY_NET=lan
  ip netns add "$sw"
  deploy_on_exit "ip netns del '$sw'"
  ip -n "$sw" link add br0 type bridge
  # No IGMP querier on this LAN: flood multicast instead of snooping.
  ip -n "$sw" link set br0 type bridge mcast_snooping 0
  ip -n "$sw" link set br0 up
  for ((i = 1; i <= n; i++)); do
    h="$prefix-h$i"
    ip netns add "$h"
    deploy_on_exit "ip netns del '$h'"
    ip link add eth0 netns "$h" type veth peer name "p$i" netns "$sw"
    ip -n "$sw" link set "p$i" master br0 up
    ip -n "$h" link set lo up
    ip -n "$h" addr add "10.60.0.$i/24" dev eth0
    ip -n "$h" link set eth0 up
    ip -n "$h" route add 224.0.0.0/4 dev eth0
  done
}

# deploy_routed_up PREFIX N: hosts PREFIX-h1..hN each in its own subnet 10.60.i.0/24 (eth0 =
# 10.60.i.2), joined by a router PREFIX-rt (10.60.i.1) that forwards unicast but not multicast:
# DDS's multicast discovery cannot cross it, a discovery server can.
deploy_routed_up() {
  local prefix="$1" n="$2" i h rt="$1-rt"
  DEPLOY_NET=routed
  ip netns add "$rt"
  deploy_on_exit "ip netns del '$rt'"
  ip -n "$rt" link set lo up
  ip netns exec "$rt" sysctl -q -w net.ipv4.ip_forward=1
  for ((i = 1; i <= n; i++)); do
    h="$prefix-h$i"
    ip netns add "$h"
    deploy_on_exit "ip netns del '$h'"
    ip link add eth0 netns "$h" type veth peer name "p$i" netns "$rt"
    ip -n "$rt" addr add "10.60.$i.1/24" dev "p$i"
    ip -n "$rt" link set "p$i" up
    ip -n "$h" link set lo up
    ip -n "$h" addr add "10.60.$i.2/24" dev eth0
    ip -n "$h" link set eth0 up
    ip -n "$h" route add default via "10.60.$i.1"
  done
}

# deploy_host_ip I: address of host I in the network made last.
deploy_host_ip() {
  if [[ "${DEPLOY_NET:-lan}" == routed ]]; then echo "10.60.$1.2"; else echo "10.60.0.$1"; fi
}

# Bytes received on a host's eth0 (to prove that data crossed the LAN, not shared memory).
deploy_rx_bytes() { ip -n "$1" -j -s link show eth0 | sed -E 's/.*"rx":\{"bytes":([0-9]+).*/\1/'; }

# ---- frames ----

# deploy_check_frames GOT EXPECTED N: same lines, N of them.
deploy_check_frames() {
  local got="$1" want="$2" n="$3" lines
  lines=$(wc -l < "$got")
  [[ "$lines" == "$n" ]] || deploy_fail "$got has $lines frames, want $n"
  diff -u "$want" "$got" > /dev/null || { diff -u "$want" "$got" | head -20 >&2; deploy_fail "$got differs from $want"; }
}

# deploy_local_run OUTDIR DOMAIN FRAMES: player + frame_sink on this host with the default
# profile; writes OUTDIR/frames.txt (the reference for the other variants).
deploy_local_run() {
  local out="$1" domain="$2" frames="$3" clip
  clip="$(deploy_clip)"
  mkdir -p "$out"
  deploy_bg "$out/sink.log" "$SINK" --domain "$domain" --out "$out/frames.txt"
  local sink=$DEPLOY_PID
  "$PLAYER" --dataset "$clip" --domain "$domain" --frames "$frames" --startup-timeout 30 \
    > "$out/player.log" 2>&1 || deploy_fail "local player failed: $(tail -3 "$out/player.log")"
  deploy_wait "$sink" 20
  [[ "$DEPLOY_RC" == 0 ]] || deploy_fail "local sink exited $DEPLOY_RC: $(tail -3 "$out/sink.log")"
  [[ "$(wc -l < "$out/frames.txt")" == "$frames" ]] || deploy_fail "local run got $(wc -l < "$out/frames.txt") frames"
}

# ---- the whole pipeline, region by region (as `cogmap run` starts it) ----

DEPLOY_OUTPUTS=(trace.csv codes.csv loops.csv map_poses.txt vo_poses.txt)
DEPLOY_REGIONS=(vo localview hd grid0 grid1 grid2 dg bvc expmap)
# Arguments every region of deploy_pipeline gets besides its own (e.g. --checkpoint-every 5).
DEPLOY_REGION_ARGS=()

# Hooks a test may redefine: the namespace a process runs in ("" = this host) and its DDS
# profiles file ("" = FASTRTPS_DEFAULT_PROFILES_FILE as exported).
deploy_host_of() { echo ""; }
# The three-host split of the netns tests (hosts $PREFIX-h1..h3): h1 player, vo, localview;
# h2 hd and the grids (the networks); h3 dg, bvc, expmap.
deploy_three_hosts() {
  deploy_host_of() {
    case "$1" in
      player | vo | localview) echo "$PREFIX-h1" ;;
      hd | grid*) echo "$PREFIX-h2" ;;
      dg | bvc | expmap) echo "$PREFIX-h3" ;;
    esac
  }
}
deploy_profile_of() { echo ""; }

# deploy_cmd_for NAME CMD...: sets DEPLOY_CMD to CMD run in NAME's namespace with its profile
# (an array, so that deploy_bg's pid is the process itself, not a subshell).
deploy_cmd_for() {
  local name="$1" host profile
  shift
  host="$(deploy_host_of "$name")"
  profile="$(deploy_profile_of "$name")"
  DEPLOY_CMD=()
  [[ -n "$profile" ]] && DEPLOY_CMD+=(env "FASTRTPS_DEFAULT_PROFILES_FILE=$profile")
  [[ -n "$host" ]] && DEPLOY_CMD+=(ip netns exec "$host")
  DEPLOY_CMD+=("$@")
}

# deploy_reference_run OUT FRAMES DOMAIN: `cogmap run` on this host; checks its outputs exist.
deploy_reference_run() {
  local out="$1" frames="$2" domain="$3" f
  # (Its exit code also covers assembling map.pb with cogmap-mapfile, not compared here.)
  "$COGMAP_BIN_DIR/cogmap" run --dataset "$(deploy_clip)" --frames "$frames" --out "$out" \
    --domain "$domain" --config "$COGMAP_SOURCE_DIR/config/default.yaml" --no-report \
    > "$out.log" 2>&1 || true
  for f in "${DEPLOY_OUTPUTS[@]}"; do
    [[ -s "$out/$f" ]] || { tail -n 5 "$out.log"; deploy_fail "reference run wrote no $f"; }
  done
}

deploy_require_pipeline() {
  local e
  for e in cogmap cogmap-player cogmap-vo cogmap-localview cogmap-hd cogmap-grid cogmap-dg cogmap-bvc cogmap-expmap; do
    [[ -x "$COGMAP_BIN_DIR/$e" ]] || deploy_skip "$e not built (the pipeline test needs every region)"
  done
}

# deploy_pipeline VARIANT OUT DOMAIN FRAMES REFERENCE: every region and the player, then the
# outputs must equal REFERENCE's byte for byte.
deploy_pipeline() {
  local variant="$1" out="$2" domain="$3" frames="$4" ref="$5" name exe f t=$SECONDS
  local config="$COGMAP_SOURCE_DIR/config/default.yaml"
  mkdir -p "$out/logs" "$out/state"
  declare -A pids=()
  for name in "${DEPLOY_REGIONS[@]}"; do
    local extra=()
    exe="cogmap-$name"
    case "$name" in
      grid*) exe=cogmap-grid; extra=(--module "${name#grid}") ;;
      dg) extra=(--impl learned) ;;
      bvc) extra=(--out "$out") ;;
      expmap) extra=(--out "$out" --odometry-source vo) ;;
    esac
    deploy_cmd_for "$name" "$COGMAP_BIN_DIR/$exe" --config "$config" --domain "$domain" \
      --name "$name" --state-dir "$out/state" "${extra[@]}" "${DEPLOY_REGION_ARGS[@]}"
    deploy_bg "$out/logs/$name.log" "${DEPLOY_CMD[@]}"
    pids[$name]=$DEPLOY_PID
  done
  deploy_cmd_for player "$PLAYER" --dataset "$(deploy_clip)" --domain "$domain" --name player \
    --frames "$frames" --wait-subscribers 2 --wait-regions "$(IFS=,; echo "${DEPLOY_REGIONS[*]}")" \
    --timeout "${DEPLOY_TIMEOUT:-60}" --startup-timeout "${DEPLOY_TIMEOUT:-60}"
  "${DEPLOY_CMD[@]}" > "$out/logs/player.log" 2>&1 ||
    { tail -n 3 "$out/logs/player.log"; deploy_fail "$variant: player failed"; }
  for name in "${!pids[@]}"; do
    deploy_wait "${pids[$name]}" 30
    [[ "$DEPLOY_RC" == 0 ]] || { tail -n 5 "$out/logs/$name.log"; deploy_fail "$variant: $name exited $DEPLOY_RC"; }
  done
  for f in "${DEPLOY_OUTPUTS[@]}"; do
    cmp -s "$ref/$f" "$out/$f" ||
      { diff "$ref/$f" "$out/$f" | head -n 6; deploy_fail "$variant: $f differs from the one-host run"; }
  done
  deploy_log "$variant: ${#DEPLOY_OUTPUTS[@]} outputs identical to the one-host run ($((SECONDS - t)) s for $frames frames)"
}

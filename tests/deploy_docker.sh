#!/usr/bin/env bash
# Containers for real (opt-in: COGMAP_DOCKER_TEST=1; measured 12-19 min on 2 cores, most of it the image
# build): starts Debian's dockerd with its data and exec roots under a temporary folder, makes
# the base image with debootstrap + docker import (rootfs tarball cached in /var/cache/cogmap),
# validates deploy/compose.yaml, builds docker/Dockerfile, runs the whole pipeline with
# `docker-compose up` on the first frames of KITTI_sequence_1, compares its outputs with a local
# `cogmap run` of the same frames, and `down`s. Install the engine first:
# scripts/deploy_docker_setup.sh. Exit 77 (skipped) when not asked for or not possible.
#
# COGMAP_DOCKER_FRAMES (default 20), COGMAP_DOCKER_CACHE (default /var/cache/cogmap),
# COGMAP_DOCKER_DATA_ROOT (keep images/layers there between runs; default: temporary).
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

[[ "${COGMAP_DOCKER_TEST:-0}" == 1 ]] ||
  deploy_skip "container test is opt-in (it builds an image: 12-19 min on 2 cores); run with COGMAP_DOCKER_TEST=1"
[[ "$(id -u)" == 0 ]] || deploy_skip "needs root to run dockerd"
for tool in dockerd docker-compose debootstrap; do
  command -v "$tool" > /dev/null || deploy_skip "$tool missing: run scripts/deploy_docker_setup.sh"
done
DOCKER=/usr/bin/docker  # the engine's own client (another docker CLI may come first on PATH)
[[ -x "$DOCKER" ]] || deploy_skip "/usr/bin/docker missing: run scripts/deploy_docker_setup.sh"
COGMAP="$COGMAP_BIN_DIR/cogmap"
deploy_require_bins "$COGMAP"
CLIP="$(deploy_clip)"
FRAMES="${COGMAP_DOCKER_FRAMES:-20}"
CACHE="${COGMAP_DOCKER_CACHE:-/var/cache/cogmap}"
SRC="$COGMAP_SOURCE_DIR"
deploy_tmpdir docker
WORK="$DEPLOY_TMP"
T0=$SECONDS
declare -A PHASE_S=()
phase_start() { PHASE_NAME="$1"; PHASE_T=$SECONDS; deploy_log "$1"; }
phase_end() { PHASE_S[$PHASE_NAME]=$((SECONDS - PHASE_T)); }

# ---- engine ----
phase_start "dockerd (data and exec roots under $WORK)"
DATA_ROOT="${COGMAP_DOCKER_DATA_ROOT:-$WORK/data}"
mkdir -p "$DATA_ROOT" "$WORK/exec"
export DOCKER_HOST="unix://$WORK/docker.sock"
# No iptables here: no NAT, no default bridge; the compose network is a plain Linux bridge.
deploy_bg "$WORK/dockerd.log" dockerd --data-root "$DATA_ROOT" --exec-root "$WORK/exec" \
  --pidfile "$WORK/dockerd.pid" -H "$DOCKER_HOST" --iptables=false --ip6tables=false \
  --bridge=none
DOCKERD=$DEPLOY_PID
# Stop the engine gracefully (it unmounts its layers), then by force.
deploy_on_exit "kill -TERM $DOCKERD 2> /dev/null; for _ in \$(seq 100); do kill -0 $DOCKERD 2> /dev/null || break; sleep 0.2; done; deploy_kill $DOCKERD; grep ' $WORK/' /proc/mounts | cut -d' ' -f2 | sort -r | xargs -r -n1 umount -l"
for _ in $(seq 150); do
  "$DOCKER" info > /dev/null 2>&1 && break
  kill -0 "$DOCKERD" 2> /dev/null || { tail -n 20 "$WORK/dockerd.log"; deploy_skip "dockerd cannot start here (log above)"; }
  sleep 0.2
done
"$DOCKER" info > /dev/null 2>&1 || { tail -n 20 "$WORK/dockerd.log"; deploy_fail "dockerd did not answer in 30 s"; }
deploy_log "engine: $("$DOCKER" version --format '{{.Server.Version}}'), storage $("$DOCKER" info --format '{{.Driver}}')"
phase_end

# ---- base image ----
phase_start "base image debian:bookworm-slim (debootstrap + docker import, cache $CACHE)"
DOCKER="$DOCKER" "$SRC/scripts/deploy_docker_base.sh" --cache "$CACHE" --tag debian:bookworm-slim
phase_end

# ---- compose file ----
phase_start "docker-compose config -q"
COMPOSE=(docker-compose -p "cogmaptest$$" -f "$SRC/deploy/compose.yaml")
export COGMAP_IMAGE=cogmap:test COGMAP_DATASET="$CLIP" COGMAP_OUT="$WORK/compose_out"
export COGMAP_CONFIG="$SRC/config" COGMAP_FRAMES="$FRAMES" COGMAP_DOMAIN=71 COMPOSE_PROFILES=vo
"${COMPOSE[@]}" config -q
phase_end

# ---- image ----
phase_start "docker build (docker/Dockerfile, services only)"
# A clean context: the work tree's files less what git ignores (build folders, data).
mkdir -p "$WORK/context"
(cd "$SRC" && git ls-files -z -c -o --exclude-standard | tar --null -T - -cf -) | tar -xf - -C "$WORK/context"
# shellcheck disable=SC2016
"$DOCKER" build --network host -f "$WORK/context/docker/Dockerfile" -t cogmap:test \
  --build-arg "COGMAP_ONLY=oracle;common;player;cogmap;hd;grid;dg;localview;calib;expmap;eval;plot;report;vo;synth" \
  --build-arg "TARGETS=cogmap cogmap-player cogmap-vo cogmap-oracle cogmap-localview cogmap-hd cogmap-grid cogmap-dg cogmap-bvc cogmap-expmap cogmap-mapfile" \
  --build-arg "JOBS=$(nproc)" "$WORK/context" > "$WORK/build.log" 2>&1 ||
  { tail -n 40 "$WORK/build.log"; deploy_fail "docker build failed (log above)"; }
deploy_log "image: $("$DOCKER" image inspect cogmap:test --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}')"
"$DOCKER" run --rm --network none cogmap:test cogmap-player --help > /dev/null ||
  deploy_fail "the image cannot run cogmap-player"
phase_end

# ---- reference ----
phase_start "local cogmap run ($FRAMES frames)"
# (Its exit code also covers assembling map.pb with cogmap-mapfile, not compared here.)
"$COGMAP" run --dataset "$CLIP" --frames "$FRAMES" --out "$WORK/local_out" --domain 70 \
  --config "$SRC/config/default.yaml" --no-report > "$WORK/local_run.log" 2>&1 || true
grep -q "outputs in" "$WORK/local_run.log" || { tail -n 20 "$WORK/local_run.log"; deploy_fail "local run failed"; }
phase_end

# ---- compose run ----
phase_start "docker-compose up ($FRAMES frames)"
mkdir -p "$COGMAP_OUT"
deploy_on_exit "${COMPOSE[*]} down -v --remove-orphans > /dev/null 2>&1"
"${COMPOSE[@]}" up -d > "$WORK/up.log" 2>&1 || { cat "$WORK/up.log"; deploy_fail "docker-compose up failed"; }
expmap_id="$("${COMPOSE[@]}" ps -q expmap)"
rc="$(timeout 600 "$DOCKER" wait "$expmap_id" || echo timeout)"
"${COMPOSE[@]}" logs --no-color > "$WORK/compose.log" 2>&1 || true
[[ "$rc" == 0 ]] || { tail -n 40 "$WORK/compose.log"; deploy_fail "expmap container exited $rc"; }
for s in player vo localview hd grid0 grid1 grid2 dg; do
  id="$("${COMPOSE[@]}" ps -q "$s")"
  src="$(timeout 120 "$DOCKER" wait "$id" || echo timeout)"
  [[ "$src" == 0 ]] || { grep "^cogmap.*${s}_1" "$WORK/compose.log" | tail -n 20; deploy_fail "$s container exited $src"; }
done
phase_end
"${COMPOSE[@]}" down -v --remove-orphans > /dev/null 2>&1

# ---- compare ----
compared=0
for f in map_poses.txt vo_poses.txt trace.csv codes.csv loops.csv; do
  [[ -f "$WORK/local_out/$f" ]] || deploy_fail "local run wrote no $f"
  [[ -f "$COGMAP_OUT/$f" ]] || deploy_fail "compose run wrote no $f"
  cmp -s "$WORK/local_out/$f" "$COGMAP_OUT/$f" ||
    { diff "$WORK/local_out/$f" "$COGMAP_OUT/$f" | head -n 10; deploy_fail "$f differs between the local and the compose run"; }
  compared=$((compared + 1))
done
((compared > 0)) || deploy_fail "no output files to compare"
[[ "$(wc -l < "$COGMAP_OUT/trace.csv")" -ge "$FRAMES" ]] || deploy_fail "compose trace.csv is short"
deploy_log "$compared output files identical to the local run"

for p in "dockerd (data and exec roots under $WORK)" "base image debian:bookworm-slim (debootstrap + docker import, cache $CACHE)" \
  "docker-compose config -q" "docker build (docker/Dockerfile, services only)" "local cogmap run ($FRAMES frames)" \
  "docker-compose up ($FRAMES frames)"; do
  printf '  %5s s  %s\n' "${PHASE_S[$p]:-?}" "$p"
done
deploy_log "passed in $((SECONDS - T0)) s"

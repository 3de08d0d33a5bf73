#!/usr/bin/env bash
# deploy/compose.yaml (and the security override) validate offline with `docker-compose config
# -q`, have one service per region (three grids) plus the player, and run the VO by default.
# Skips (77) when docker-compose is not installed (scripts/deploy_docker_setup.sh installs it).
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

command -v docker-compose > /dev/null ||
  deploy_skip "docker-compose missing: run scripts/deploy_docker_setup.sh"
D="$COGMAP_SOURCE_DIR/deploy"
export COGMAP_DATASET=/nonexistent/dataset COGMAP_OUT=/tmp/cogmap_compose_out
compose() { docker-compose --project-directory "$D" "$@"; }

compose -f "$D/compose.yaml" config -q || deploy_fail "compose.yaml does not validate"
COMPOSE_PROFILES=oracle,viewer compose -f "$D/compose.yaml" config -q ||
  deploy_fail "compose.yaml with profiles oracle,viewer does not validate"
compose -f "$D/compose.yaml" -f "$D/compose.secure.yaml" config -q ||
  deploy_fail "compose.yaml + compose.secure.yaml do not validate"

services="$(compose -f "$D/compose.yaml" config --services | sort | tr '\n' ' ')"
for s in player vo oracle localview hd grid0 grid1 grid2 dg bvc expmap viewer; do
  [[ " $services " == *" $s "* ]] || deploy_fail "no service $s (have: $services)"
done
cfg="$(compose -f "$D/compose.yaml" config)"
grep -q "FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/profiles_udp.xml" <<< "$cfg" ||
  deploy_fail "the DDS profile is not set through the environment"
grep -q "/nonexistent/dataset:/data:ro" <<< "$cfg" || deploy_fail "the dataset volume is not COGMAP_DATASET"
grep -q "driver: bridge" <<< "$cfg" || deploy_fail "no bridge network"
for g in 0 1 2; do
  grep -A14 "^  grid$g:" <<< "$cfg" | grep -q -- "- '$g'" || deploy_fail "grid$g does not run module $g"
done
sec="$(compose -f "$D/compose.yaml" -f "$D/compose.secure.yaml" config)"
grep -A25 "^  grid1:" <<< "$sec" | grep -q "/etc/cogmap/security/grid1/profiles.xml" ||
  deploy_fail "security override: grid1 does not use its own identity"
grep -A40 "^  grid1:" <<< "$sec" | grep -q ":/config:ro" ||
  deploy_fail "security override dropped grid1's other volumes"
deploy_log "compose files validate: $services"

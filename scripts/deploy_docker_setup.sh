#!/usr/bin/env bash
# Installs what the opt-in container test (tests/deploy_docker.sh, COGMAP_DOCKER_TEST=1) needs:
# Debian's Docker engine (docker.io: dockerd, containerd, runc), docker-compose 1.29 and
# debootstrap (the base image is made locally: no registry is reachable). Not part of
# scripts/setup.sh: the everyday build and CI do not need it. Idempotent.
set -euo pipefail
PACKAGES=(docker.io docker-compose debootstrap iproute2)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "deploy_docker_setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
[[ "$(id -u)" -eq 0 ]] || SUDO="sudo"
echo "deploy_docker_setup: installing ${missing[*]}"
$SUDO apt-get update -qq
# The test starts its own dockerd; the package must not try to start a system one.
DEBIAN_FRONTEND=noninteractive RUNLEVEL=1 $SUDO apt-get install -y -qq --no-install-recommends \
  "${missing[@]}"

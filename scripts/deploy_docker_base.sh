#!/usr/bin/env bash
# Makes the Docker base image debian:bookworm-slim without a registry: debootstrap (minbase) a
# Debian 12 root file system from this machine's apt mirror, cache it as a tarball, and
# `docker import` it. The image gets this machine's apt sources, so `apt-get install` in the
# Dockerfile's build stage reaches the same mirror (build with --network host).
#
#   deploy_docker_base.sh [--cache DIR] [--tag NAME]     (DOCKER_HOST selects the engine)
# --cache: where the tarball is kept (default /var/cache/cogmap; rebuilt when older than 30 days)
# --tag:   image name (default debian:bookworm-slim, the Dockerfile's default BASE_IMAGE)
set -euo pipefail
CACHE=/var/cache/cogmap
TAG=debian:bookworm-slim
SUITE=bookworm
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cache) CACHE="$2"; shift 2 ;;
    --tag) TAG="$2"; shift 2 ;;
    -h | --help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
DOCKER="${DOCKER:-/usr/bin/docker}"
TARBALL="$CACHE/rootfs-$SUITE-minbase.tar"

# The mirror this machine's apt uses (first URIs:/deb line of its sources).
apt_mirror() {
  local m
  m="$(grep -hs -m1 -E '^URIs:' /etc/apt/sources.list.d/*.sources | awk '{print $2}')"
  [[ -n "$m" ]] || m="$(grep -hs -m1 -E '^deb ' /etc/apt/sources.list | awk '{print $2}')"
  [[ -n "$m" ]] || { echo "no apt mirror configured on this machine" >&2; return 1; }
  echo "$m"
}

make_tarball() {
  command -v debootstrap > /dev/null || { echo "debootstrap missing: scripts/deploy_docker_setup.sh" >&2; exit 2; }
  local root mirror
  mkdir -p "$CACHE"
  root="$(mktemp -d "$CACHE/rootfs.XXXXXX")"
  trap 'rm -rf "$root"' EXIT
  mirror="$(apt_mirror)"
  echo "debootstrap $SUITE (minbase) into $root"
  debootstrap --variant=minbase "$SUITE" "$root" "$mirror" > "$CACHE/debootstrap.log" 2>&1 ||
    { tail -n 20 "$CACHE/debootstrap.log" >&2; exit 1; }
  # Same apt sources as this machine (updates and security suites included).
  rm -f "$root/etc/apt/sources.list"
  cp /etc/apt/sources.list.d/*.sources "$root/etc/apt/sources.list.d/" 2> /dev/null ||
    cp /etc/apt/sources.list "$root/etc/apt/sources.list"
  # Like the official slim images: no apt caches, no docs.
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/* "$root"/usr/share/doc/* \
    "$root"/usr/share/man/*
  tar --numeric-owner -C "$root" -cf "$TARBALL.tmp" .
  mv "$TARBALL.tmp" "$TARBALL"
  rm -rf "$root"
  trap - EXIT
}

if [[ ! -s "$TARBALL" || -n "$(find "$TARBALL" -mtime +30 2> /dev/null)" ]]; then
  make_tarball
else
  echo "using cached $TARBALL"
fi
if "$DOCKER" info > /dev/null 2>&1; then
  # Re-importing the same tarball would make a new image id and void the build cache of every
  # layer above it: import only when the tag does not already hold this tarball.
  key="$(stat -c %s-%Y "$TARBALL")"
  have="$("$DOCKER" image inspect --format '{{ index .Config.Labels "cogmap.rootfs" }}' "$TAG" 2> /dev/null || true)"
  if [[ "$have" == "$key" ]]; then
    echo "$TAG already holds $TARBALL"
  else
    "$DOCKER" import -c 'CMD ["/bin/bash"]' -c "LABEL cogmap.rootfs=$key" "$TARBALL" "$TAG" > /dev/null
    echo "imported $TARBALL as $TAG"
  fi
else
  echo "no Docker engine answers (DOCKER_HOST=${DOCKER_HOST:-unset}): tarball only"
fi

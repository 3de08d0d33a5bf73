#!/usr/bin/env bash
# Installs the Debian 12 packages cogmap needs; skips what is present (idempotent).
set -euo pipefail
PACKAGES=(
  build-essential cmake ninja-build pkg-config git clang-format clang-tidy
  clang libclang-rt-14-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libopencv-dev libceres-dev libyaml-cpp-dev
  libprotobuf-dev protobuf-compiler libspdlog-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev zlib1g-dev libdeflate-dev libtbb-dev libhnswlib-dev
  iproute2 openssl nftables python3
  libcpp-httplib-dev cyclonedds-dev cyclonedds-tools chromium fonts-dejavu-core
)
missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

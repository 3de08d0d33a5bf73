#!/usr/bin/env bash
# The deployment variants of the DDS profiles are up to date with deploy/dds/profiles.xml
# (deploy/dds/make_profiles.sh output) and Fast DDS accepts each of them (a participant is made).
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

deploy_require_bins "$PLAYER"
CLIP="$(deploy_clip)"
deploy_tmpdir profiles
WORK="$DEPLOY_TMP"
DDS="$COGMAP_SOURCE_DIR/deploy/dds"

"$DDS/make_profiles.sh" --out "$WORK" > /dev/null
for f in profiles_udp.xml profiles_discovery_client.xml; do
  diff -u "$DDS/$f" "$WORK/$f" ||
    deploy_fail "deploy/dds/$f is stale: run deploy/dds/make_profiles.sh"
done
"$DDS/make_profiles.sh" --out "$WORK/shm" --with-shm --discovery-server 10.1.2.3:11811,10.1.2.4:11812 > /dev/null
grep -q "44.53.01.5f.45.50.52.4f.53.49.4d.41" "$WORK/shm/profiles_discovery_client.xml" ||
  deploy_fail "second discovery server missing"
if "$DDS/make_profiles.sh" --out "$WORK/bad" --discovery-server nonsense > /dev/null 2>&1; then
  deploy_fail "make_profiles.sh accepted a server without a port"
fi

for f in "$DDS/profiles.xml" "$DDS/profiles_udp.xml" "$DDS/profiles_discovery_client.xml" \
  "$WORK/shm/profiles_udp.xml" "$WORK/shm/profiles_discovery_client.xml"; do
  FASTRTPS_DEFAULT_PROFILES_FILE="$f" "$PLAYER" --dataset "$CLIP" --domain 68 --check-config \
    > "$WORK/check.log" 2>&1 || deploy_fail "$f rejected: $(tail -n3 "$WORK/check.log")"
  # Fast DDS reports XML problems on stderr but may still go on with defaults.
  if grep -q "XMLPARSER" "$WORK/check.log"; then deploy_fail "$f: $(grep -m2 XMLPARSER "$WORK/check.log")"; fi
done
deploy_log "profiles up to date and accepted by Fast DDS"

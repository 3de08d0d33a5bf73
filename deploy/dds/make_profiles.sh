#!/usr/bin/env bash
# Makes the deployment variants of deploy/dds/profiles.xml. Each variant is profiles.xml with only
# its participant profile "cogmap_participant" replaced, so that the writer/reader QoS profiles
# stay the same everywhere (Fast DDS loads one file: FASTRTPS_DEFAULT_PROFILES_FILE).
#
#   make_profiles.sh [--out DIR] [--discovery-server IP:PORT[,IP:PORT...]] [--with-shm]
#
# writes DIR/profiles_udp.xml              UDPv4 only, multicast discovery (regions on other hosts
#                                          or in network namespaces / containers sharing /dev/shm)
#        DIR/profiles_discovery_client.xml UDPv4 only, discovery through `fastdds discovery`
#                                          servers (default 127.0.0.1:11811; server ids 0, 1, ...
#                                          in the order given)
# --with-shm keeps the shared-memory transport in both (regions on one host then use SHM among
# themselves). The checked-in files are this script's output with the defaults
# (tests/deploy_profiles.sh checks that they are up to date).
#
# Library use: `source make_profiles.sh --lib` defines cogmap_profile_with_participant.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BASE="${COGMAP_BASE_PROFILES:-$HERE/profiles.xml}"

# cogmap_profile_with_participant BASE SNIPPET_FILE OUT: BASE with its <participant
# profile_name="cogmap_participant"> element replaced by the contents of SNIPPET_FILE.
cogmap_profile_with_participant() {
  local base="$1" snippet="$2" out="$3"
  grep -q '<participant profile_name="cogmap_participant"' "$base" ||
    { echo "$base: no participant profile cogmap_participant" >&2; return 1; }
  awk -v snip="$snippet" '
    /<participant profile_name="cogmap_participant"/ {
      while ((getline line < snip) > 0) print line
      skip = 1; next
    }
    skip && /<\/participant>/ { skip = 0; next }
    !skip { print }' "$base" > "$out.tmp"
  mv "$out.tmp" "$out"
}

# Transports of the participant: UDPv4, plus SHM with --with-shm.
transports_xml() {
  local with_shm="$1"
  echo "        <userTransports>"
  [[ "$with_shm" == 1 ]] && echo "          <transport_id>cogmap_shm</transport_id>"
  echo "          <transport_id>cogmap_udp</transport_id>"
  echo "        </userTransports>"
  echo "        <useBuiltinTransports>false</useBuiltinTransports>"
}

# The GUID prefix `fastdds discovery -i N` uses: 44.53.<N>.5f.45.50.52.4f.53.49.4d.41.
server_prefix() { printf '44.53.%02x.5f.45.50.52.4f.53.49.4d.41' "$1"; }

udp_participant() {
  cat <<XML
    <!-- Variant made by deploy/dds/make_profiles.sh: UDPv4 only (no shared memory), multicast
         discovery (239.255.0.1). For regions on several hosts, or in network namespaces or
         containers that would otherwise see each other's /dev/shm. -->
    <participant profile_name="cogmap_participant" is_default_profile="true">
      <rtps>
$(transports_xml "$1")
      </rtps>
    </participant>
XML
}

discovery_client_participant() {
  local with_shm="$1" servers="$2" id=0 entry ip port
  cat <<XML
    <!-- Variant made by deploy/dds/make_profiles.sh: discovery through \`fastdds discovery\`
         server(s) $servers instead of multicast (networks without multicast, or many hosts).
         Start server i with: fastdds discovery -i i -l IP -p PORT -->
    <participant profile_name="cogmap_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
XML
  IFS=',' read -r -a entries <<< "$servers"
  for entry in "${entries[@]}"; do
    ip="${entry%:*}"
    port="${entry##*:}"
    [[ "$ip" != "$entry" && -n "$ip" && "$port" =~ ^[0-9]+$ ]] ||
      { echo "bad --discovery-server entry '$entry' (want IP:PORT)" >&2; return 1; }
    cat <<XML
              <RemoteServer prefix="$(server_prefix "$id")">
                <metatrafficUnicastLocatorList>
                  <locator><udpv4><address>$ip</address><port>$port</port></udpv4></locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
XML
    id=$((id + 1))
  done
  cat <<XML
            </discoveryServersList>
          </discovery_config>
        </builtin>
$(transports_xml "$with_shm")
      </rtps>
    </participant>
XML
}

main() {
  local out="$HERE" servers="127.0.0.1:11811" with_shm=0
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --out) out="$2"; shift 2 ;;
      --discovery-server) servers="$2"; shift 2 ;;
      --with-shm) with_shm=1; shift ;;
      -h|--help) sed -n '2,18p' "${BASH_SOURCE[0]}"; return 0 ;;
      *) echo "unknown argument $1 (see --help)" >&2; return 2 ;;
    esac
  done
  mkdir -p "$out"
  local snip
  snip="$(mktemp)"
  udp_participant "$with_shm" > "$snip"
  cogmap_profile_with_participant "$BASE" "$snip" "$out/profiles_udp.xml"
  discovery_client_participant "$with_shm" "$servers" > "$snip"
  cogmap_profile_with_participant "$BASE" "$snip" "$out/profiles_discovery_client.xml"
  rm -f "$snip"
  echo "wrote $out/profiles_udp.xml $out/profiles_discovery_client.xml"
}

if [[ "${1:-}" != "--lib" ]]; then main "$@"; fi

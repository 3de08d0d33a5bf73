#!/usr/bin/env bash
# DDS Security for cogmap (Fast DDS builtin plugins: PKI-DH authentication, Access-Permissions
# access control, AES-GCM-GMAC crypto). Makes, in OUT:
#   ca.key ca.pem                 the cogmap CA (identity CA and permissions CA; keep ca.key safe)
#   governance.xml/.p7s           domain rules: only authenticated participants may join; discovery,
#                                 liveliness and topic data encrypted; read/write access control
#   <region>/key.pem cert.pem     identity of the region (CN=<region>), signed by the CA
#   <region>/permissions.xml/.p7s what the region may publish / subscribe (its own outputs / inputs)
#   <region>/profiles.xml         the DDS profiles file for that region: BASE (profiles.xml) with the
#                                 security properties added to its participant. Select it with
#                                 FASTRTPS_DEFAULT_PROFILES_FILE=OUT/<region>/profiles.xml
# Idempotent: the CA and existing keys/certificates are kept (as long as the certificate is
# valid and signed by this CA); XML documents are rewritten and re-signed only when they change.
#
#   make_certs.sh OUT [--regions "player vo ..."] [--base PROFILES.xml] [--uri-root DIR]
#                     [--domains MIN-MAX] [--days N]
# --uri-root: where OUT will be seen by the processes (e.g. /etc/cogmap/security inside a
#             container); the file: URIs in the profiles point there. Default: OUT itself.
# --base:     profiles file to secure (default deploy/dds/profiles.xml; use profiles_udp.xml or
#             profiles_discovery_client.xml for several hosts).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
DEFAULT_REGIONS="player vo oracle localview hd grid0 grid1 grid2 dg bvc expmap viz echo monitor"

# Topics (docs/architecture.md §2 and libs/transport/include/cogmap/transport/topics.h).
T_FRAMES=cogmap/frames/stereo
T_ODOM=cogmap/vo/odometry
T_VIEW=cogmap/localview/activation
T_HD=cogmap/hd/state
T_GRID=cogmap/grid/state
T_CODE=cogmap/dg/code
T_BVC=cogmap/bvc/activation
T_MAP=cogmap/map/update
T_DONE=cogmap/control/frame_done
T_CONTROL=cogmap/control/command
T_HEALTH=cogmap/health

# Every region reports health and follows the player's control commands (end of stream).
COMMON_PUB="$T_HEALTH"
COMMON_SUB="$T_CONTROL"

# publish_of REGION / subscribe_of REGION: topics (space separated) of the permissions grant.
publish_of() {
  case "$1" in
    player) echo "$T_FRAMES $T_CONTROL" ;;
    vo | oracle) echo "$T_ODOM" ;;
    localview) echo "$T_VIEW" ;;
    hd) echo "$T_HD" ;;
    grid*) echo "$T_GRID" ;;
    dg) echo "$T_CODE" ;;
    bvc) echo "$T_BVC" ;;
    expmap) echo "$T_MAP $T_DONE" ;;
    viz | echo | monitor) echo "" ;;        # observers publish only their health
    sink) echo "$T_DONE" ;;                 # tests/frame_sink: test-only identity
    *) return 1 ;;
  esac
}
subscribe_of() {
  case "$1" in
    player) echo "$T_DONE $T_HEALTH" ;;
    vo | oracle | localview) echo "$T_FRAMES" ;;
    hd) echo "$T_ODOM $T_VIEW" ;;
    grid*) echo "$T_ODOM $T_HD $T_VIEW" ;;
    dg) echo "$T_GRID" ;;
    bvc) echo "$T_FRAMES $T_ODOM $T_HD" ;;
    expmap) echo "$T_ODOM $T_CODE $T_VIEW $T_HD $T_GRID $T_BVC" ;;
    viz | echo) echo "cogmap/*" ;;          # read-only tools see every topic
    monitor) echo "$T_DONE $T_HEALTH" ;;    # the supervisor of `cogmap run`
    sink) echo "$T_FRAMES" ;;
    *) return 1 ;;
  esac
}

OUT=""
REGIONS="$DEFAULT_REGIONS"
BASE="$HERE/../dds/profiles.xml"
URI_ROOT=""
DOMAIN_MIN=0
DOMAIN_MAX=232
DAYS=3650
ORG="cogmap"

usage() { sed -n '2,24p' "${BASH_SOURCE[0]}"; }

parse_args() {
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --regions) REGIONS="$2"; shift 2 ;;
      --base) BASE="$2"; shift 2 ;;
      --uri-root) URI_ROOT="$2"; shift 2 ;;
      --domains) DOMAIN_MIN="${2%-*}"; DOMAIN_MAX="${2#*-}"; shift 2 ;;
      --days) DAYS="$2"; shift 2 ;;
      -h | --help) usage; exit 0 ;;
      -*) echo "unknown option $1 (see --help)" >&2; exit 2 ;;
      *) [[ -z "$OUT" ]] || { echo "one output folder only" >&2; exit 2; }; OUT="$1"; shift ;;
    esac
  done
  [[ -n "$OUT" ]] || { usage >&2; exit 2; }
  [[ -f "$BASE" ]] || { echo "base profiles file $BASE not found" >&2; exit 2; }
  command -v openssl > /dev/null || { echo "openssl is not installed" >&2; exit 2; }
  mkdir -p "$OUT"
  OUT="$(cd "$OUT" && pwd)"
  URI_ROOT="${URI_ROOT:-$OUT}"
  local r
  for r in $REGIONS; do
    publish_of "$r" > /dev/null || { echo "unknown region '$r'" >&2; exit 2; }
  done
}

# ---- certificates ----

make_ca() {
  if [[ -s "$OUT/ca.key" && -s "$OUT/ca.pem" ]] && openssl x509 -in "$OUT/ca.pem" -noout -checkend 86400 > /dev/null; then
    return
  fi
  echo "making CA $OUT/ca.pem"
  (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$OUT/ca.key")
  openssl req -x509 -new -key "$OUT/ca.key" -sha256 -days "$DAYS" -subj "/C=XX/O=$ORG/CN=$ORG CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$OUT/ca.pem" 2> /dev/null
  # A new CA invalidates everything signed by the old one.
  rm -f "$OUT"/*/cert.pem "$OUT"/*.p7s "$OUT"/*/*.p7s
}

subject_of() { echo "CN=$1,O=$ORG,C=XX"; }

make_identity() {
  local r="$1" d="$OUT/$1"
  mkdir -p "$d"
  if [[ -s "$d/key.pem" && -s "$d/cert.pem" ]] &&
    openssl verify -CAfile "$OUT/ca.pem" "$d/cert.pem" > /dev/null 2>&1 &&
    openssl x509 -in "$d/cert.pem" -noout -checkend 86400 > /dev/null &&
    [[ "$(openssl x509 -in "$d/cert.pem" -noout -pubkey)" == "$(openssl pkey -in "$d/key.pem" -pubout)" ]]; then
    return
  fi
  echo "making identity $d/cert.pem (CN=$r)"
  [[ -s "$d/key.pem" ]] || (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$d/key.pem")
  openssl req -new -key "$d/key.pem" -subj "/C=XX/O=$ORG/CN=$r" -out "$d/cert.csr"
  openssl x509 -req -in "$d/cert.csr" -CA "$OUT/ca.pem" -CAkey "$OUT/ca.key" -sha256 \
    -days "$DAYS" -set_serial "0x$(openssl rand -hex 16)" -out "$d/cert.pem" 2> /dev/null
  rm -f "$d/cert.csr"
}

# sign_if_changed NEW_XML DEST_XML: installs NEW_XML as DEST_XML and signs it (S/MIME, by the CA)
# into DEST.p7s, unless DEST_XML already has that content and a valid signature.
sign_if_changed() {
  local new="$1" dest="$2" p7s="${2%.xml}.p7s"
  if [[ -f "$dest" && -f "$p7s" ]] && cmp -s "$new" "$dest" &&
    openssl smime -verify -in "$p7s" -CAfile "$OUT/ca.pem" -out /dev/null > /dev/null 2>&1; then
    rm -f "$new"
    return
  fi
  mv "$new" "$dest"
  openssl smime -sign -in "$dest" -text -out "$p7s" -signer "$OUT/ca.pem" -inkey "$OUT/ca.key"
  echo "signed $p7s"
}

# ---- governance and permissions ----

domains_xml() {
  echo "<domains><id_range><min>$DOMAIN_MIN</min><max>$DOMAIN_MAX</max></id_range></domains>"
}

make_governance() {
  local tmp="$OUT/governance.xml.new"
  cat > "$tmp" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- cogmap governance (made by deploy/security/make_certs.sh). Unauthenticated participants
     cannot join; discovery, liveliness and the data of every cogmap topic are encrypted
     (AES-GCM); every submessage (data, heartbeat, acknowledgement) is signed, so an outsider can
     neither read nor forge them; every reader and writer is checked against the participant's
     signed permissions. Whole RTPS messages are not signed again (rtps_protection_kind NONE):
     Fast DDS 2.9.1 aborts on an assertion (SecurityManager.cpp:2272, encode_rtps_message) when
     a protected message is flushed after its last reader went away, as at shutdown. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $(domains_xml)
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
  sign_if_changed "$tmp" "$OUT/governance.xml"
}

topics_xml() {
  local t
  for t in "$@"; do echo "            <topic>$t</topic>"; done
}

make_permissions() {
  local r="$1" tmp="$OUT/$1/permissions.xml.new" pub sub not_before not_after
  read -r -a pub <<< "$COMMON_PUB $(publish_of "$r")"
  read -r -a sub <<< "$COMMON_SUB $(subscribe_of "$r")"
  # The grant is valid as long as the identity certificate.
  not_before="$(date -u -d "$(openssl x509 -in "$OUT/$r/cert.pem" -noout -startdate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)"
  not_after="$(date -u -d "$(openssl x509 -in "$OUT/$r/cert.pem" -noout -enddate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)"
  cat > "$tmp" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of cogmap region "$r" (made by deploy/security/make_certs.sh): it may publish
     only its own outputs and subscribe only to its inputs; everything else is denied. In any
     DDS partition: a rule without <partitions> allows only the default one, and "cogmap run"
     uses one per run (cogmap-run-ID), observers ("cogmap echo") subscribe to "*" and "". -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${r}_grant">
      <subject_name>$(subject_of "$r")</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        $(domains_xml)
        <publish>
          <topics>
$(topics_xml "${pub[@]}")
          </topics>
          <partitions><partition>*</partition></partitions>
        </publish>
        <subscribe>
          <topics>
$(topics_xml "${sub[@]}")
          </topics>
          <partitions><partition>*</partition></partitions>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign_if_changed "$tmp" "$OUT/$r/permissions.xml"
}

# ---- per-region profiles file ----

make_profile() {
  local r="$1" root="$URI_ROOT" tmp="$OUT/$1/profiles.xml.new"
  awk -v ca="file://$root/ca.pem" -v cert="file://$root/$r/cert.pem" -v key="file://$root/$r/key.pem" \
    -v gov="file://$root/governance.p7s" -v perm="file://$root/$r/permissions.p7s" -v region="$r" '
    function prop(name, value) {
      printf "          <property><name>%s</name><value>%s</value></property>\n", name, value
    }
    /<participant profile_name="cogmap_participant"/ { inside = 1 }
    { print }
    inside && /<rtps>/ {
      print "        <!-- DDS Security of region " region " (deploy/security/make_certs.sh) -->"
      print "        <propertiesPolicy>"
      print "          <properties>"
      prop("dds.sec.auth.plugin", "builtin.PKI-DH")
      prop("dds.sec.auth.builtin.PKI-DH.identity_ca", ca)
      prop("dds.sec.auth.builtin.PKI-DH.identity_certificate", cert)
      prop("dds.sec.auth.builtin.PKI-DH.private_key", key)
      prop("dds.sec.access.plugin", "builtin.Access-Permissions")
      prop("dds.sec.access.builtin.Access-Permissions.permissions_ca", ca)
      prop("dds.sec.access.builtin.Access-Permissions.governance", gov)
      prop("dds.sec.access.builtin.Access-Permissions.permissions", perm)
      prop("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC")
      print "          </properties>"
      print "        </propertiesPolicy>"
      inside = 0
    }' "$BASE" > "$tmp"
  grep -q "dds.sec.auth.plugin" "$tmp" || { echo "$BASE: no <rtps> in participant cogmap_participant" >&2; exit 1; }
  mv "$tmp" "$OUT/$r/profiles.xml"
}

main() {
  parse_args "$@"
  make_ca
  make_governance
  local r
  for r in $REGIONS; do
    make_identity "$r"
    make_permissions "$r"
    make_profile "$r"
  done
  echo "security material for: $REGIONS in $OUT (profiles: $OUT/<region>/profiles.xml)"
}

main "$@"

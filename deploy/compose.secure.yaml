# DDS Security for deploy/compose.yaml: each region runs with its own identity, permissions and
# profiles file (made by deploy/security/make_certs.sh). Use:
#   deploy/security/make_certs.sh out/security --uri-root /etc/cogmap/security \
#     --base deploy/dds/profiles_udp.xml
#   COGMAP_SECURITY=$PWD/out/security docker-compose -f deploy/compose.yaml \
#     -f deploy/compose.secure.yaml up -d
# The folder holds private keys: it is mounted read-only, and each container could be given only
# its own subfolder plus ca.pem and governance.p7s (kept simple here).
version: "3.8"

# Compose merges volumes by their path in the container: this only adds the security folder.
x-security: &security
  - ${COGMAP_SECURITY:-../out/security}:/etc/cogmap/security:ro

services:
  player:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/player/profiles.xml}
  vo:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/vo/profiles.xml}
  oracle:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/oracle/profiles.xml}
  localview:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/localview/profiles.xml}
  hd:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/hd/profiles.xml}
  grid0:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/grid0/profiles.xml}
  grid1:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/grid1/profiles.xml}
  grid2:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/grid2/profiles.xml}
  dg:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/dg/profiles.xml}
  bvc:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/bvc/profiles.xml}
  expmap:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/expmap/profiles.xml}
  viewer:
    volumes: *security
    environment: {FASTRTPS_DEFAULT_PROFILES_FILE: /etc/cogmap/security/viz/profiles.xml}

# cogmap in containers: one service per brain region (three grid modules), the player, and an
# optional viewer; lockstep, so the services may start in any order. Build the image first
# (docker/Dockerfile), then from the repository root:
#
#   COGMAP_DATASET=$PWD/data/KITTI_sequence_1 COGMAP_OUT=$PWD/out/compose \
#     docker-compose -f deploy/compose.yaml up -d
#   docker wait cogmap_expmap_1          # expmap exits after the last frame, outputs written
#   docker-compose -f deploy/compose.yaml down
#
# Variables (environment or deploy/.env):
#   COGMAP_IMAGE    image (default cogmap:latest)
#   COGMAP_DATASET  KITTI-layout folder on the host, mounted read-only at /data
#   COGMAP_OUT      output folder on the host (map, trajectories, state/ checkpoints), at /out
#   COGMAP_CONFIG   folder with the system config default.yaml (default ../config), at /config
#   COGMAP_DOMAIN   DDS domain id (default 0); a second system on the same network uses another
#   COGMAP_FRAMES   number of frames (default -1: all)
#   COGMAP_ODOMETRY vo (default) or oracle: set COMPOSE_PROFILES=oracle and COGMAP_ODOMETRY=oracle
#                   to replace the VO by poses.txt
#   COGMAP_WAIT_REGIONS the regions the player waits for (their --name, comma-separated);
#                   default vo,localview,hd,grid0,grid1,grid2,dg,bvc,expmap (put oracle for vo with
#                   the oracle profile)
#   COGMAP_DDS_PROFILE DDS profiles file inside the image (FASTRTPS_DEFAULT_PROFILES_FILE).
#                   Default /etc/cogmap/profiles_udp.xml: UDPv4 only. Each container has its own
#                   /dev/shm, so shared memory cannot carry data between containers; UDPv4 over the
#                   bridge network does, with multicast discovery.
#                   /etc/cogmap/profiles_discovery_client.xml uses a discovery server instead
#                   (regenerate it with deploy/dds/make_profiles.sh --discovery-server IP:PORT).
#
# Networking: the services share the bridge network "cogmap" (multicast works on it). With
# `network_mode: host` instead, add `ipc: host` to every service (Fast DDS then sees one host and
# uses shared memory, which needs one /dev/shm) or keep the UDP-only profile: with host networking
# and separate /dev/shm, Fast DDS takes the containers for one host and its shared-memory
# deliveries are lost.
#
# Security: deploy/security/make_certs.sh OUT --uri-root /etc/cogmap/security \
#   --base deploy/dds/profiles_udp.xml, then add deploy/compose.secure.yaml:
#   COGMAP_SECURITY=OUT docker-compose -f deploy/compose.yaml -f deploy/compose.secure.yaml up -d
version: "3.8"

x-region: &region
  image: ${COGMAP_IMAGE:-cogmap:latest}
  environment:
    FASTRTPS_DEFAULT_PROFILES_FILE: ${COGMAP_DDS_PROFILE:-/etc/cogmap/profiles_udp.xml}
  volumes:
    - ${COGMAP_CONFIG:-../config}:/config:ro
    - ${COGMAP_OUT:-../out/compose}:/out
  networks: [cogmap]
  init: true              # forwards SIGTERM: a stopped region writes its checkpoint
  stop_grace_period: 30s
  restart: "no"

services:
  player:
    <<: *region
    command: [cogmap-player, --dataset, /data, --domain, "${COGMAP_DOMAIN:-0}", --name, player,
              --frames, "${COGMAP_FRAMES:--1}", --wait-subscribers, "2",
              --wait-regions, "${COGMAP_WAIT_REGIONS:-vo,localview,hd,grid0,grid1,grid2,dg,bvc,expmap}",
              --timeout, "${COGMAP_TIMEOUT:-60}", --startup-timeout, "300"]
    volumes:
      - ${COGMAP_DATASET:-../data/sequence}:/data:ro

  vo:
    <<: *region
    profiles: [vo]
    command: [cogmap-vo, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, vo, --state-dir, /out/state]

  oracle:
    <<: *region
    profiles: [oracle]
    command: [cogmap-oracle, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, oracle, --state-dir, /out/state, --dataset, /data]
    volumes:
      - ${COGMAP_CONFIG:-../config}:/config:ro
      - ${COGMAP_OUT:-../out/compose}:/out
      - ${COGMAP_DATASET:-../data/sequence}:/data:ro

  localview:
    <<: *region
    command: [cogmap-localview, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, localview, --state-dir, /out/state]

  hd:
    <<: *region
    command: [cogmap-hd, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, hd, --state-dir, /out/state]

  grid0:
    <<: *region
    command: [cogmap-grid, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, grid0, --state-dir, /out/state, --module, "0"]

  grid1:
    <<: *region
    command: [cogmap-grid, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, grid1, --state-dir, /out/state, --module, "1"]

  grid2:
    <<: *region
    command: [cogmap-grid, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, grid2, --state-dir, /out/state, --module, "2"]

  dg:
    <<: *region
    command: [cogmap-dg, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, dg, --state-dir, /out/state, --impl, "${COGMAP_DG_IMPL:-learned}"]

  bvc:
    <<: *region
    command: [cogmap-bvc, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, bvc, --state-dir, /out/state, --out, /out]

  expmap:
    <<: *region
    command: [cogmap-expmap, --config, /config/default.yaml, --domain, "${COGMAP_DOMAIN:-0}",
              --name, expmap, --state-dir, /out/state, --out, /out,
              --odometry-source, "${COGMAP_ODOMETRY:-vo}"]

  # Optional: prints every map update as JSON lines (COMPOSE_PROFILES=vo,viewer).
  viewer:
    <<: *region
    profiles: [viewer]
    command: [cogmap, echo, cogmap/map/update, --domain, "${COGMAP_DOMAIN:-0}"]

networks:
  cogmap:
    driver: bridge

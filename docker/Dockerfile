# cogmap images. Build from the repository root:
#   docker build -f docker/Dockerfile -t cogmap:latest .
#   (no registry reachable: --build-arg BASE_IMAGE=... or make debian:bookworm-slim with
#    scripts/deploy_docker_base.sh; apt needs the network: add --network host where the engine
#    has no NAT, e.g. a dockerd started with --iptables=false as tests/deploy_docker.sh does)
# Every cogmap executable is on PATH; the first argument selects it:
#   docker run --rm cogmap:latest cogmap-vo --help
# Build arguments: BASE_IMAGE (default debian:bookworm-slim), COGMAP_ONLY (libs/services folders to
# build, default all), TARGETS (ninja targets, default all), JOBS (parallel compile jobs).
ARG BASE_IMAGE=debian:bookworm-slim

# ---- build stage: compilers and the -dev packages of scripts/setup.sh ----
FROM ${BASE_IMAGE} AS build
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/setup.sh /tmp/setup.sh
RUN bash /tmp/setup.sh && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . /src
ARG COGMAP_ONLY=""
ARG TARGETS=all
ARG JOBS=2
RUN rm -rf /src/build* && \
    cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOGMAP_BUILD_TESTS=OFF \
      -DCOGMAP_BUILD_BENCHMARKS=OFF "-DCOGMAP_ONLY=${COGMAP_ONLY}" && \
    ninja -C /build -j"${JOBS}" ${TARGETS}
# The runtime stage installs exactly the Debian packages that own the shared libraries the
# executables load (docker/runtime-packages.sh: ldd -> dpkg -S), nothing else.
RUN mkdir -p /out/bin && \
    find /build/bin -maxdepth 1 -type f -perm -u+x -exec cp {} /out/bin/ \; && \
    sh /src/docker/runtime-packages.sh /out/bin/* > /out/runtime-packages.txt && \
    echo "runtime packages: $(tr '\n' ' ' < /out/runtime-packages.txt)"

# ---- runtime stage: the executables and their shared libraries only ----
FROM ${BASE_IMAGE} AS runtime
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /out/runtime-packages.txt /usr/share/cogmap/runtime-packages.txt
RUN apt-get update -qq && \
    xargs -a /usr/share/cogmap/runtime-packages.txt apt-get install -y -qq --no-install-recommends && \
    rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb
COPY --from=build /out/bin/ /opt/cogmap/bin/
# Configuration next to the executables (services look in <bin>/../share/cogmap), DDS profiles
# where libs/transport looks in containers (/etc/cogmap/profiles.xml; override with
# FASTRTPS_DEFAULT_PROFILES_FILE, e.g. /etc/cogmap/profiles_udp.xml).
COPY config/ /opt/cogmap/share/cogmap/
COPY deploy/dds/ /etc/cogmap/
COPY docker/entrypoint.sh /opt/cogmap/bin/cogmap-entrypoint
ENV PATH=/opt/cogmap/bin:${PATH}
WORKDIR /work
ENTRYPOINT ["/opt/cogmap/bin/cogmap-entrypoint"]
CMD ["cogmap", "--help"]

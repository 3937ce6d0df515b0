# heatgeo on Debian 12, in three stages (docs/deployment.md):
#   build     the README's build commands (its Deployment section):
#             scripts/install-deps.sh, then cmake
#             (the server and the web viewer; npm ci fetches the viewer's pinned packages)
#   balancer  Debian's nginx with docker/nginx.conf and compose's
#             replicas.conf (docker/nginx-replicas.conf), as a non-root user
#   runtime   (the default target) heatgeo-server and the viewer on
#             debian:12-slim with only the shared libraries it links, non-root
# Build from the repository root:
#   docker build -f docker/Dockerfile -t heatgeo-server .
#   docker build -f docker/Dockerfile --target balancer -t heatgeo-balancer .

FROM debian:12 AS build
WORKDIR /src
# The package list first: this layer is rebuilt only when the list changes.
COPY deps/debian-packages.txt deps/
COPY scripts/install-deps.sh scripts/
RUN scripts/install-deps.sh
COPY . .
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF -DHEATGEO_BUILD_BENCH=OFF -DHEATGEO_WITH_CGAL=OFF
RUN cmake --build build -j2 --target heatgeo-server heatgeo_web

FROM debian:12-slim AS balancer
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10002 heatgeo-nginx \
 && useradd --uid 10002 --gid 10002 --no-log-init --home-dir /var/lib/heatgeo-nginx --create-home heatgeo-nginx \
 && install -d -o heatgeo-nginx -g heatgeo-nginx /var/lib/heatgeo-nginx/temp
COPY docker/nginx.conf /etc/heatgeo/nginx.conf
COPY docker/nginx-replicas.conf /etc/heatgeo/replicas.conf
# Numeric, so that Kubernetes can verify runAsNonRoot (docker/k8s/base).
USER 10002:10002
EXPOSE 8080
STOPSIGNAL SIGQUIT
ENTRYPOINT ["nginx", "-p", "/var/lib/heatgeo-nginx/", "-c", "/etc/heatgeo/nginx.conf", "-e", "stderr"]

FROM debian:12-slim AS runtime
# Exactly the packages the binary's shared libraries come from (checked by
# tests/cluster/test_deploy_files.py against ldd of the built binary), and
# curl for the health check.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libcholmod3 libmetis5 libopenblas0-pthread libcpp-httplib0.11 libspdlog1.10 \
      libprometheus-cpp-core1.0 libembree3-3 libtbb12 libssl3 libbrotli1 zlib1g curl \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10001 heatgeo \
 && useradd --uid 10001 --gid 10001 --no-log-init --home-dir /var/lib/heatgeo --create-home heatgeo \
 && install -d -o heatgeo -g heatgeo /var/lib/heatgeo/data
COPY --from=build /src/build/server/heatgeo-server /usr/local/bin/heatgeo-server
# The web viewer, where the server looks for it: <exe>/../share/heatgeo/web.
COPY --from=build /src/build/web/dist /usr/local/share/heatgeo/web
USER 10001:10001
# Listen on every interface inside the container; data on the shared volume.
ENV HEATGEO_HOST=0.0.0.0 \
    HEATGEO_PORT=8080 \
    HEATGEO_DATA_DIR=/var/lib/heatgeo/data
VOLUME /var/lib/heatgeo/data
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=15s --retries=3 \
  CMD curl -fsS "http://127.0.0.1:${HEATGEO_PORT}/healthz" >/dev/null || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/heatgeo-server"]

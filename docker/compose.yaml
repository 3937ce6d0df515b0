# Three heatgeo replicas sharing one volume behind Debian's nginx
# (docs/deployment.md). From the repository root:
#   docker compose -f docker/compose.yaml up --build
# then http://127.0.0.1:8080 is the balancer. Every replica reaches the
# balancer at http://balancer:8080 to have uploads prepared on their owner.
name: heatgeo

x-replica: &replica
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: runtime
  # The README's `docker build -t heatgeo-server` names the same image.
  image: heatgeo-server:latest
  volumes:
    - meshes:/var/lib/heatgeo/data
  restart: unless-stopped
  # SIGTERM: the replica keeps serving for its drain (HEATGEO_DRAIN_SECONDS,
  # 5 s) while nginx moves to the next replica on its first refused
  # connection, then finishes the requests in flight; a large prepare can
  # take tens of seconds.
  stop_grace_period: 60s
  expose:
    - "8080"

x-replica-env: &replica-env
  HEATGEO_BALANCER_URL: http://balancer:8080
  HEATGEO_CACHE_MB: "2048"
  HEATGEO_LOG_LEVEL: info

services:
  heatgeo-1:
    <<: *replica
    hostname: heatgeo-1
    environment:
      <<: *replica-env
      HEATGEO_REPLICA_NAME: heatgeo-1
  heatgeo-2:
    <<: *replica
    hostname: heatgeo-2
    environment:
      <<: *replica-env
      HEATGEO_REPLICA_NAME: heatgeo-2
  heatgeo-3:
    <<: *replica
    hostname: heatgeo-3
    environment:
      <<: *replica-env
      HEATGEO_REPLICA_NAME: heatgeo-3

  balancer:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: balancer
    image: heatgeo-balancer:latest
    ports:
      - "8080:8080"
    restart: unless-stopped
    # nginx resolves heatgeo-1..3 at request time (docker/nginx-replicas.conf),
    # so replicas may restart on their own; at first start it waits for them.
    depends_on:
      heatgeo-1: {condition: service_healthy}
      heatgeo-2: {condition: service_healthy}
      heatgeo-3: {condition: service_healthy}

volumes:
  meshes: {}

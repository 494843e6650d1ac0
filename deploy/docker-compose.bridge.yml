# The gamatr process set on a compose bridge network with the LAN config
# (deploy/cyclonedds-lan.xml): DDS discovery by multicast on the bridge and
# by unicast to the services' names. A scaled service's name resolves to
# one of its containers, so the sims of a worker find each other by
# multicast; on a network without it, name every host as a peer
# (GAMATR_DDS_PEER0..2, GAMATR_DDS_MULTICAST=false; docs/deploy.md).
# Restart policies, the monitor and the named volume gamatr-data as in
# docker-compose.yml.
#   docker compose -f deploy/docker-compose.bridge.yml up --build --scale sim=4
version: "3.7"
x-gamatr: &gamatr
  image: ${GAMATR_IMAGE:-gamatr:latest}
  build:
    context: ${GAMATR_CONTEXT:-..}
    dockerfile: ${GAMATR_DOCKERFILE:-deploy/Dockerfile}
    args:
      BASE: ${BASE:-debian:bookworm}
  environment:
    GAMATR_DOMAIN: ${GAMATR_DOMAIN:-42}
    GAMATR_PREFIX: ${GAMATR_PREFIX:-gamatr}
    GAMATR_DDS_CONFIG: ""
    CYCLONEDDS_URI: file:///opt/gamatr/deploy/cyclonedds-lan.xml
    GAMATR_DDS_PEER0: learner
    GAMATR_DDS_PEER1: sim
    GAMATR_DDS_PEER2: monitor
  networks: [gamatr]
  restart: on-failure

services:
  learner:
    <<: *gamatr
    command: >
      gamatr-learner --algo ${GAMATR_ALGO:-ga-matr} --scenario ${GAMATR_SCENARIO:-paper-2x8}
      --iterations ${GAMATR_ITERATIONS:-600} --seed ${GAMATR_SEED:-1}
      --checkpoint /data/checkpoint.pt --csv /data/learner.csv ${GAMATR_SETS:-}
    volumes:
      - gamatr-data:/data
    stop_grace_period: 60s
  monitor:
    <<: *gamatr
    command: >
      gamatr-monitor record --db /data/monitor.db --http-host 0.0.0.0
      --http-port ${GAMATR_HTTP_PORT:-8080}
    ports:
      - "${GAMATR_HTTP_PORT:-8080}:${GAMATR_HTTP_PORT:-8080}"
    volumes:
      - gamatr-data:/data
  sim:
    <<: *gamatr
    command: gamatr-sim --envs ${GAMATR_ENVS:-20}
    depends_on: [learner]

networks:
  gamatr: {}

volumes:
  gamatr-data:

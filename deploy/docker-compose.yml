# The gamatr process set in containers, host networking (DDS over the
# loopback config on one machine):
#   docker compose -f deploy/docker-compose.yml up --build --scale sim=4
# The learner, the monitor (dashboard and /metrics on GAMATR_HTTP_PORT) and
# the sims restart when they fail; the learner continues from the
# checkpoint in the named volume gamatr-data, which also holds the
# monitor's database and the learning curve. Settings come from the
# environment: GAMATR_ALGO, GAMATR_SCENARIO, GAMATR_ITERATIONS,
# GAMATR_ENVS, GAMATR_DOMAIN, GAMATR_SEED, GAMATR_HTTP_PORT, GAMATR_SETS
# (extra learner flags, e.g. "--set T_max=200"), GAMATR_IMAGE, BASE.
# Failover: `--profile failover` adds learner-standby, a second learner on
# the same volume that takes over from the checkpoint when the active one
# dies (gamatr-learner --standby); the one that comes back stands by.
version: "3.7"
x-gamatr: &gamatr
  image: ${GAMATR_IMAGE:-gamatr:latest}
  build:
    context: ${GAMATR_CONTEXT:-..}
    dockerfile: ${GAMATR_DOCKERFILE:-deploy/Dockerfile}
    args:
      BASE: ${BASE:-debian:bookworm}
  network_mode: host
  restart: on-failure
  environment:
    GAMATR_DOMAIN: ${GAMATR_DOMAIN:-42}
    GAMATR_PREFIX: ${GAMATR_PREFIX:-gamatr}
    GAMATR_DDS_CONFIG: ${GAMATR_DDS_CONFIG:-loopback}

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
  learner-standby:
    <<: *gamatr
    profiles: [failover]
    command: >
      gamatr-learner --algo ${GAMATR_ALGO:-ga-matr} --scenario ${GAMATR_SCENARIO:-paper-2x8}
      --iterations ${GAMATR_ITERATIONS:-600} --seed ${GAMATR_SEED:-1}
      --checkpoint /data/checkpoint.pt --csv /data/learner.csv ${GAMATR_SETS:-} --standby
    volumes:
      - gamatr-data:/data
    stop_grace_period: 60s
  monitor:
    <<: *gamatr
    command: >
      gamatr-monitor record --db /data/monitor.db --http-port ${GAMATR_HTTP_PORT:-8080}
    volumes:
      - gamatr-data:/data
  sim:
    <<: *gamatr
    command: gamatr-sim --envs ${GAMATR_ENVS:-20}
    depends_on: [learner]

volumes:
  gamatr-data:

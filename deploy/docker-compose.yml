# The gamatr process set in containers, host networking (DDS over the
# loopback config on one machine):
#   docker compose -f deploy/docker-compose.yml up --build --scale sim=4
# Settings come from the environment: GAMATR_ALGO, GAMATR_SCENARIO,
# GAMATR_ITERATIONS, GAMATR_ENVS, GAMATR_DOMAIN, GAMATR_SEED, GAMATR_SETS
# (extra learner flags, e.g. "--set T_max=200"), GAMATR_IMAGE, BASE.
version: "3.7"
x-gamatr: &gamatr
  image: ${GAMATR_IMAGE:-gamatr:latest}
  build:
    context: ${GAMATR_CONTEXT:-..}
    dockerfile: ${GAMATR_DOCKERFILE:-deploy/Dockerfile}
    args:
      BASE: ${BASE:-debian:bookworm}
  network_mode: host
  environment:
    GAMATR_DOMAIN: ${GAMATR_DOMAIN:-42}
    GAMATR_PREFIX: ${GAMATR_PREFIX:-gamatr}
    GAMATR_DDS_CONFIG: ${GAMATR_DDS_CONFIG:-loopback}

services:
  learner:
    <<: *gamatr
    command: >
      gamatr-learner --algo ${GAMATR_ALGO:-ga-matr} --scenario ${GAMATR_SCENARIO:-paper-2x8}
      --iterations ${GAMATR_ITERATIONS:-30} --seed ${GAMATR_SEED:-1}
      --checkpoint /data/checkpoint.pt --csv /data/learner.csv ${GAMATR_SETS:-}
    volumes:
      - ${GAMATR_DATA:-./data}:/data
    stop_grace_period: 60s
  sim:
    <<: *gamatr
    command: gamatr-sim --envs ${GAMATR_ENVS:-4}
    depends_on: [learner]

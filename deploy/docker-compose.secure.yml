# DDS Security for either compose file: every service with its role's
# credentials (deploy/pki.sh), mounted read-only; participants without
# them, or with an identity of another CA, see nothing of the run.
#   deploy/pki.sh deploy/pki
#   docker compose -f deploy/docker-compose.yml -f deploy/docker-compose.secure.yml up --scale sim=4
# GAMATR_PKI: the credentials directory (default deploy/pki).
services:
  learner:
    environment:
      GAMATR_DDS_SECURITY: /pki/learner
    volumes:
      - ${GAMATR_PKI:-./pki}:/pki:ro
  monitor:
    environment:
      GAMATR_DDS_SECURITY: /pki/monitor
    volumes:
      - ${GAMATR_PKI:-./pki}:/pki:ro
  sim:
    environment:
      GAMATR_DDS_SECURITY: /pki/sim
    volumes:
      - ${GAMATR_PKI:-./pki}:/pki:ro

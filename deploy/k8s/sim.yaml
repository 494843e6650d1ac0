# The sims: replicas = workers x M (paper-2x8: 2 workers x 2 agents = 4).
# Each sim takes a free slot (worker, agent) from the learner, so scaling
# is one command:
#   kubectl scale deployment/sim --replicas=6     # 3 workers of M = 2
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sim
  labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: sim}
spec:
  replicas: 4
  selector:
    matchLabels: {app.kubernetes.io/name: sim}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: sim}
    spec:
      containers:
        - name: sim
          image: localhost/gamatr-runtime:latest
          command: [gamatr-sim, --envs, "20"]
          envFrom:
            - configMapRef: {name: gamatr-env}
          volumeMounts:
            - {name: dds, mountPath: /etc/gamatr, readOnly: true}
          resources:
            requests: {cpu: "250m", memory: 256Mi}
      volumes:
        - name: dds
          configMap: {name: gamatr-dds}

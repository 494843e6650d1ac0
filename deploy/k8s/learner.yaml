# The learner: one replica (Recreate: never two at once), its checkpoint,
# learning curve on a persistent volume; restarted by the kubelet, it
# continues from the checkpoint. A headless Service gives the sims its
# address for unicast discovery.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: gamatr-checkpoints
  labels: {app.kubernetes.io/part-of: gamatr}
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: learner
  labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: learner}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: learner}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: learner}
    spec:
      terminationGracePeriodSeconds: 60
      containers:
        - name: learner
          image: localhost/gamatr-runtime:latest
          command: [gamatr-learner, --algo, ga-matr, --scenario, paper-2x8,
                    --iterations, "600", --seed, "1", --min-workers, "2",
                    --checkpoint, /data/checkpoint.pt, --csv, /data/learner.csv]
          envFrom:
            - configMapRef: {name: gamatr-env}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: dds, mountPath: /etc/gamatr, readOnly: true}
          resources:
            requests: {cpu: "1", memory: 3Gi}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: gamatr-checkpoints}
        - name: dds
          configMap: {name: gamatr-dds}
---
apiVersion: v1
kind: Service
metadata:
  name: gamatr-learner
  labels: {app.kubernetes.io/part-of: gamatr}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: learner}
  ports:
    - {name: dds, port: 7400, protocol: UDP}

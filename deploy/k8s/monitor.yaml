# The monitor: records every metric into SQLite on its own volume and
# serves the dashboard and /metrics (Prometheus) on port 8080, published
# by the Service gamatr-monitor (also the sims' unicast peer).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: gamatr-monitor-db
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
  name: monitor
  labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: monitor}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: monitor}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: gamatr, app.kubernetes.io/name: monitor}
    spec:
      containers:
        - name: monitor
          image: localhost/gamatr-runtime:latest
          command: [gamatr-monitor, record, --db, /data/monitor.db,
                    --http-host, 0.0.0.0, --http-port, "8080"]
          envFrom:
            - configMapRef: {name: gamatr-env}
          ports:
            - {name: http, containerPort: 8080}
          readinessProbe:
            httpGet: {path: /metrics, port: 8080}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: dds, mountPath: /etc/gamatr, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: gamatr-monitor-db}
        - name: dds
          configMap: {name: gamatr-dds}
---
apiVersion: v1
kind: Service
metadata:
  name: gamatr-monitor
  labels: {app.kubernetes.io/part-of: gamatr}
spec:
  selector: {app.kubernetes.io/name: monitor}
  ports:
    - {name: http, port: 8080, targetPort: 8080}
---
# The monitor's pod address for the sims' unicast discovery.
apiVersion: v1
kind: Service
metadata:
  name: gamatr-monitor-dds
  labels: {app.kubernetes.io/part-of: gamatr}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: monitor}
  ports:
    - {name: dds, port: 7400, protocol: UDP}

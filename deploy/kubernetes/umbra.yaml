# Umbra on Kubernetes: the coordinator as a StatefulSet with a PersistentVolumeClaim for its
# store and spool, a Service for workers and clients, workers as a Deployment (scale it, or let
# the HPA below do it), the token as a Secret. Apply:
#   kubectl create namespace umbra
#   kubectl -n umbra create secret generic umbra-token --from-literal=token="$(openssl rand -hex 24)"
#   kubectl -n umbra apply -f deploy/kubernetes/umbra.yaml
# Renders go to the "renders" volume (a ReadWriteMany claim your storage class provides, shared
# with the artists' machines); without one, use `umbra fetch`.
apiVersion: v1
kind: Service
metadata: {name: umbra-coordinator, labels: {app: umbra, role: coordinator}}
spec:
  selector: {app: umbra, role: coordinator}
  ports:
    - {name: grpc, port: 7878, targetPort: grpc}
    - {name: http, port: 7879, targetPort: http}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata: {name: umbra-renders}
spec:
  accessModes: [ReadWriteMany]
  resources: {requests: {storage: 500Gi}}
---
apiVersion: apps/v1
kind: StatefulSet
metadata: {name: umbra-coordinator, labels: {app: umbra, role: coordinator}}
spec:
  serviceName: umbra-coordinator
  replicas: 1                      # one coordinator: its SQLite store is the farm's state
  selector: {matchLabels: {app: umbra, role: coordinator}}
  template:
    metadata:
      labels: {app: umbra, role: coordinator}
      annotations: {prometheus.io/scrape: "true", prometheus.io/port: "7879"}
    spec:
      securityContext: {runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001, runAsNonRoot: true}
      terminationGracePeriodSeconds: 30
      containers:
        - name: coordinator
          image: umbra:0.2.0
          args: ["umbra-coordinator", "--listen", "0.0.0.0:7878", "--http", "0.0.0.0:7879",
                 "--data", "/var/lib/umbra/data", "--output-root", "/srv/renders",
                 "--token-file", "/etc/umbra/token", "--log-json"]
          ports: [{name: grpc, containerPort: 7878}, {name: http, containerPort: 7879}]
          readinessProbe: {grpc: {port: 7878}, periodSeconds: 5}
          livenessProbe: {grpc: {port: 7878}, periodSeconds: 10, failureThreshold: 6}
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/umbra/data}
            - {name: renders, mountPath: /srv/renders}
            - {name: token, mountPath: /etc/umbra, readOnly: true}
      volumes:
        - {name: renders, persistentVolumeClaim: {claimName: umbra-renders}}
        - {name: token, secret: {secretName: umbra-token, items: [{key: token, path: token}]}}
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        resources: {requests: {storage: 100Gi}}   # store, blobs (assets) and spooled tiles
---
apiVersion: apps/v1
kind: Deployment
metadata: {name: umbra-worker, labels: {app: umbra, role: worker}}
spec:
  replicas: 4
  selector: {matchLabels: {app: umbra, role: worker}}
  template:
    metadata: {labels: {app: umbra, role: worker}}
    spec:
      securityContext: {runAsUser: 10001, runAsGroup: 10001, runAsNonRoot: true}
      # SIGTERM: the worker stops its tile between rows, hands the lease back and exits.
      terminationGracePeriodSeconds: 60
      containers:
        - name: worker
          image: umbra:0.2.0
          args: ["umbra-worker", "--coordinator", "umbra-coordinator:7878",
                 "--token-file", "/etc/umbra/token", "--cache", "/var/cache/umbra",
                 "--cache-size", "40", "--health", "0.0.0.0:7880", "--log-json"]
          ports: [{name: health, containerPort: 7880}]
          # SERVING once registered with the coordinator.
          readinessProbe: {grpc: {port: 7880}, periodSeconds: 5}
          livenessProbe: {grpc: {port: 7880}, periodSeconds: 20, failureThreshold: 3}
          resources:
            requests: {cpu: "8", memory: 16Gi}   # renders with every core it is given
            limits: {memory: 32Gi}               # a frame's scene (VDBs) must fit
          volumeMounts:
            - {name: cache, mountPath: /var/cache/umbra}
            - {name: token, mountPath: /etc/umbra, readOnly: true}
      volumes:
        - {name: cache, emptyDir: {sizeLimit: 50Gi}}
        - {name: token, secret: {secretName: umbra-token, items: [{key: token, path: token}]}}
---
# Scale workers on CPU use (an example: a queue-depth metric through a Prometheus adapter
# — umbra_queue_depth — is the better signal where one is installed).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata: {name: umbra-worker}
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: umbra-worker}
  minReplicas: 1
  maxReplicas: 64
  metrics:
    - type: Resource
      resource: {name: cpu, target: {type: Utilization, averageUtilization: 70}}

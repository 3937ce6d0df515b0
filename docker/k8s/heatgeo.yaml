# heatgeo on Kubernetes (docs/deployment.md): three replicas of
# one Deployment sharing a ReadWriteMany volume, a Service, and an Ingress
# for ingress-nginx that hashes on the mesh ID. Needs the map in
# ingress-nginx-configmap.yaml merged into the controller's ConfigMap.
#   kubectl apply -f docker/k8s/
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: heatgeo-meshes
  labels: {app.kubernetes.io/name: heatgeo}
spec:
  # Every replica mounts it read-write: the storage class must offer
  # ReadWriteMany with POSIX rename and hard links (NFS, CephFS, EFS).
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 50Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo}
spec:
  replicas: 3
  selector:
    matchLabels: {app.kubernetes.io/name: heatgeo}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 1, maxSurge: 1}
  template:
    metadata:
      labels: {app.kubernetes.io/name: heatgeo}
    spec:
      terminationGracePeriodSeconds: 60
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: heatgeo
          image: heatgeo-server:local  # docker build -f docker/Dockerfile -t heatgeo-server .
          ports:
            - {name: http, containerPort: 8080}
          env:
            - name: HEATGEO_REPLICA_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            # The ingress controller's own Service: POST /v1/meshes/{id}/prepare
            # through it reaches the mesh's owner (the Ingress rule has no host).
            - name: HEATGEO_BALANCER_URL
              value: http://ingress-nginx-controller.ingress-nginx.svc.cluster.local
            - name: HEATGEO_CACHE_MB
              value: "2048"
          volumeMounts:
            - {name: meshes, mountPath: /var/lib/heatgeo/data}
          readinessProbe:
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests: {cpu: "1", memory: 3Gi}
            limits: {memory: 4Gi}  # --cache-mb plus the largest prepare in flight
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
      volumes:
        - name: meshes
          persistentVolumeClaim: {claimName: heatgeo-meshes}
---
apiVersion: v1
kind: Service
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo}
spec:
  selector: {app.kubernetes.io/name: heatgeo}
  ports:
    - {name: http, port: 8080, targetPort: http}
---
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo}
  annotations:
    # Consistent hashing on the mesh ID ($heatgeo_affinity is defined by the
    # map in ingress-nginx-configmap.yaml), as in docker/nginx.conf.
    nginx.ingress.kubernetes.io/upstream-hash-by: "$heatgeo_affinity"
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout non_idempotent"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
    nginx.ingress.kubernetes.io/proxy-connect-timeout: "2"
    nginx.ingress.kubernetes.io/proxy-read-timeout: "600"
    nginx.ingress.kubernetes.io/proxy-body-size: 256m
    nginx.ingress.kubernetes.io/proxy-request-buffering: "on"
spec:
  ingressClassName: nginx
  rules:
    - http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: heatgeo
                port: {name: http}

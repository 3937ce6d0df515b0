# The balancer: Debian's nginx with docker/nginx.conf (in the image) and the
# replicas' addresses from the ConfigMap heatgeo-balancer. Two pods, so that
# one can be drained or rescheduled while the other routes; the Service
# heatgeo is the cluster's entry point (expose it with a LoadBalancer
# Service, as the example overlay does, or a Gateway route to it).
apiVersion: v1
kind: Service
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
spec:
  selector: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
  ports:
    - {name: http, port: 8080, targetPort: http}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: heatgeo-balancer
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  template:
    metadata:
      labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # preStop (5 s) plus the longest request nginx waits for (uploads and
      # prepares: proxy_read_timeout 600s would be too long to hold a node
      # drain; requests still running after 60 s are cut).
      terminationGracePeriodSeconds: 65
      securityContext:
        runAsNonRoot: true
        runAsUser: 10002  # the image's user heatgeo-nginx
        runAsGroup: 10002
        seccompProfile: {type: RuntimeDefault}
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
      containers:
        - name: nginx
          # docker build -f docker/Dockerfile --target balancer -t heatgeo-balancer .
          image: heatgeo-balancer
          imagePullPolicy: IfNotPresent
          ports:
            - {name: http, containerPort: 8080}
          volumeMounts:
            - {name: replicas, mountPath: /etc/heatgeo/replicas.conf, subPath: replicas.conf,
               readOnly: true}
            - {name: temp, mountPath: /var/lib/heatgeo-nginx/temp}
          lifecycle:
            # Keep routing while the endpoints drop this pod; then the
            # image's stop signal (SIGQUIT) lets requests in flight finish.
            preStop:
              exec: {command: [sleep, "5"]}
          startupProbe:
            tcpSocket: {port: http}
            periodSeconds: 1
            timeoutSeconds: 1
            failureThreshold: 30
          readinessProbe:
            tcpSocket: {port: http}
            periodSeconds: 5
            timeoutSeconds: 1
            failureThreshold: 2
          livenessProbe:
            tcpSocket: {port: http}
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          resources:
            requests: {cpu: 500m, memory: 256Mi}
            limits: {cpu: "2", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities: {drop: [ALL]}
      volumes:
        - name: replicas
          configMap: {name: heatgeo-balancer}
        # Request bodies up to 256 MiB are buffered here before a replica
        # sees them.
        - name: temp
          emptyDir: {sizeLimit: 2Gi}
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: heatgeo-balancer
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}
spec:
  minAvailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: balancer}

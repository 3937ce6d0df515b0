# The heatgeo replicas: a StatefulSet, so that each pod has a stable name
# (heatgeo-0..2) and DNS record (heatgeo-N.heatgeo-replicas), which are the
# balancer's consistent-hash ring members. The pods share one volume
# (storage.yaml); none has storage of its own.
apiVersion: v1
kind: Service
metadata:
  name: heatgeo-replicas
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
spec:
  # Headless: DNS answers with each ready pod's own address, never a
  # virtual IP, and stops answering for a pod that is not ready.
  clusterIP: None
  publishNotReadyAddresses: false
  selector: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
  ports:
    - {name: http, port: 8080, targetPort: http}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
spec:
  # As many as the balancer's ring has members (balancer-replicas.conf).
  replicas: 3
  serviceName: heatgeo-replicas
  # Start and stop pods independently; updates still go one pod at a time.
  podManagementPolicy: Parallel
  # A restarted pod is back in every balancer's rotation (nginx retries a
  # failed replica after its fail_timeout, 5 s) before the next one goes.
  minReadySeconds: 10
  updateStrategy:
    type: RollingUpdate
  selector:
    matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # The drain (HEATGEO_DRAIN_SECONDS) plus requests in flight: a prepare
      # of millions of vertices takes tens of seconds.
      terminationGracePeriodSeconds: 75
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001  # the image's user heatgeo
        runAsGroup: 10001  # and its group heatgeo
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile: {type: RuntimeDefault}
      topologySpreadConstraints:
        # One replica per node where the nodes allow it, then per zone.
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
      containers:
        - name: heatgeo
          # docker build -f docker/Dockerfile -t heatgeo-server .
          image: heatgeo-server
          imagePullPolicy: IfNotPresent
          ports:
            - {name: http, containerPort: 8080}
          env:
            - name: HEATGEO_REPLICA_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            # The balancer's Service: POST /v1/meshes/{id}/prepare through it
            # reaches the mesh's owner.
            - name: HEATGEO_BALANCER_URL
              value: http://heatgeo:8080
            # Solves at once and OpenBLAS's thread pool (created at start):
            # the CPU limit, rounded up; both would otherwise count every
            # core of the node.
            - name: HEATGEO_SOLVE_THREADS
              valueFrom: {resourceFieldRef: {resource: limits.cpu, divisor: "1"}}
            - name: OPENBLAS_NUM_THREADS
              valueFrom: {resourceFieldRef: {resource: limits.cpu, divisor: "1"}}
            # The solver cache: half the memory limit, in MiB (the limit
            # divided by 2 MiB); the other half holds the preparations in
            # flight and the requests' buffers.
            - name: HEATGEO_CACHE_MB
              valueFrom: {resourceFieldRef: {resource: limits.memory, divisor: 2Mi}}
            # Seconds /readyz answers 503 before the listener closes: long
            # enough for the endpoints and the balancer's DNS cache (valid=2s)
            # to drop the pod.
            - name: HEATGEO_DRAIN_SECONDS
              value: "10"
            - name: HEATGEO_LOG_LEVEL
              value: info
          volumeMounts:
            - {name: meshes, mountPath: /var/lib/heatgeo/data}
            - {name: tmp, mountPath: /tmp}
          startupProbe:
            httpGet: {path: /healthz, port: http}
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 30
          # A terminating pod leaves the endpoints at once, whatever this
          # probe says; the probe only takes out a replica that stops
          # answering, and not on one slow answer (its meshes would move).
          readinessProbe:
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 3
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            # Requests equal limits: the Guaranteed class, so the CPU limit
            # the threads are sized from is really there.
            requests: {cpu: "2", memory: 4Gi}
            limits: {cpu: "2", memory: 4Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities: {drop: [ALL]}
      volumes:
        - name: meshes
          persistentVolumeClaim: {claimName: heatgeo-meshes}
        - name: tmp
          emptyDir: {sizeLimit: 64Mi}
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: heatgeo
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}
spec:
  # A node drain takes one replica at a time; its meshes move to the next
  # replica on the ring while it is away.
  maxUnavailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: server}

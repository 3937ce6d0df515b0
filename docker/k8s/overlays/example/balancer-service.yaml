# The balancer's Service as the cluster's entry point.
apiVersion: v1
kind: Service
metadata:
  name: heatgeo
spec:
  type: LoadBalancer

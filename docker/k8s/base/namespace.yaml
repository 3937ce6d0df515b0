apiVersion: v1
kind: Namespace
metadata:
  name: heatgeo
  labels:
    # Pod Security admission: the pods meet the "restricted" profile.
    pod-security.kubernetes.io/enforce: restricted
    pod-security.kubernetes.io/enforce-version: latest

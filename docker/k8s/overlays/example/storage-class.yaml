# A ReadWriteMany class that gives the store what it needs (base/storage.yaml).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: heatgeo-meshes
spec:
  storageClassName: nfs-csi
  resources:
    requests:
      storage: 200Gi

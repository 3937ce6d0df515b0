# The shared store: every replica mounts it read-write (ReadWriteMany). What
# the store needs of the file system (docs/deployment.md, "The shared
# store"): atomic rename() and hard links (link()) within one file system,
# flock() seen across pods, and close-to-open consistency. Classes that
# provide it: NFS v4.1 or v3 with its lock manager (csi-driver-nfs,
# nfs-subdir-external-provisioner), CephFS (cephfs.csi.ceph.com), Amazon EFS
# (efs.csi.aws.com), Google Filestore (filestore.csi.storage.gke.io).
# Classes that do not: block volumes (ReadWriteOnce only: EBS, Persistent
# Disk, Ceph RBD, local volumes), object-store FUSE mounts (s3fs, gcsfuse,
# Mountpoint for S3: no hard links, no atomic rename) and SMB/CIFS shares
# (Azure Files over SMB: no hard links). The base names no class: a
# cluster's default class is seldom ReadWriteMany, so an overlay sets
# storageClassName (overlays/example does).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: heatgeo-meshes
  labels: {app.kubernetes.io/name: heatgeo, app.kubernetes.io/component: store}
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 50Gi

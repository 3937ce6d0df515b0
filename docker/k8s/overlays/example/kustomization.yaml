# An example production overlay: images from a registry at a fixed version,
# the shared claim on an NFS storage class, the balancer exposed through a
# cloud load balancer. Copy it and change the names.
#   kubectl kustomize docker/k8s/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
bases:
  - ../../base
images:
  - name: heatgeo-server
    newName: registry.example.com/heatgeo/heatgeo-server
    newTag: "1.0.0"
  - name: heatgeo-balancer
    newName: registry.example.com/heatgeo/heatgeo-balancer
    newTag: "1.0.0"
patchesStrategicMerge:
  - storage-class.yaml
  - balancer-service.yaml

# heatgeo on Kubernetes (docs/deployment.md, "Kubernetes"): three replicas
# sharing a ReadWriteMany volume, behind two nginx balancers that route each
# mesh to its owner. Render or apply with:
#   kubectl kustomize docker/k8s/overlays/example
#   kubectl apply -k docker/k8s/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
# The balancer reaches each replica by its pod's DNS name, which contains
# the namespace (balancer-replicas.conf): an overlay that changes the
# namespace changes those names too.
namespace: heatgeo
resources:
  - namespace.yaml
  - replicas.yaml
  - balancer.yaml
  - storage.yaml
configMapGenerator:
  - name: heatgeo-balancer
    files:
      - replicas.conf=balancer-replicas.conf
# The names and tags the README's build commands give the images
# (docker build -t heatgeo-server, -t heatgeo-balancer: tag "latest").
images:
  - name: heatgeo-server
    newTag: latest
  - name: heatgeo-balancer
    newTag: latest

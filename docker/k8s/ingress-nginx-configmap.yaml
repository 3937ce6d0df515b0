# Merge into the ingress-nginx controller's ConfigMap (here the name and
# namespace of the official manifests): the same maps as docker/nginx.conf,
# so that the Ingress's upstream-hash-by can hash on the mesh ID alone.
# Without them, hashing on $uri would send /v1/meshes/ID/prepare and
# /v1/meshes/ID/distance to different replicas.
apiVersion: v1
kind: ConfigMap
metadata:
  name: ingress-nginx-controller
  namespace: ingress-nginx
data:
  http-snippet: |
    map $uri $heatgeo_mesh_id {
      ~^/v1/meshes/(?<id>[^/]+)  $id;
      default                    "";
    }
    map $heatgeo_mesh_id $heatgeo_affinity {
      ""       $request_id;
      default  $heatgeo_mesh_id;
    }

# Cluster tests, label `cluster`: nginx with docker/nginx.conf in
# front of three real heatgeo-server replicas sharing one data directory, the
# upload-placement protocol against a fake balancer, and the checks of
# docker/ that need no Docker engine or Kubernetes cluster. Debian's nginx
# and kubectl (kubernetes-client) are in deps/debian-packages.txt; without
# them these tests cannot run, so configuring fails rather than skipping them.
find_program(HEATGEO_NGINX nginx PATHS /usr/sbin REQUIRED)
find_program(HEATGEO_KUBECTL kubectl REQUIRED)
find_program(HEATGEO_NODE node REQUIRED)
set(HEATGEO_PYTHON /usr/bin/python3)

# The Kubernetes API schemas the manifests are validated against.
set(schema_deps ${CMAKE_CURRENT_BINARY_DIR}/schema)
include(NpmCi)
heatgeo_npm_ci(TARGET heatgeo_k8s_schema PACKAGE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/schema
               OUT_DIR ${schema_deps}
               COMMENT "npm ci (Kubernetes API schemas, pinned by tests/cluster/schema/package-lock.json)")

foreach(script test_cluster test_placement test_deploy_files test_k8s_manifests test_drain)
  add_test(NAME cluster_${script}
           COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(cluster_${script} PROPERTIES TIMEOUT 120 LABELS cluster
                       ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>;HEATGEO_KUBECTL=${HEATGEO_KUBECTL};HEATGEO_NODE=${HEATGEO_NODE};HEATGEO_K8S_SCHEMA_MODULES=${schema_deps}/node_modules")
endforeach()

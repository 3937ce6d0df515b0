# Cluster tests, label `cluster`: nginx with docker/nginx.conf in
# front of three real heatgeo-server replicas sharing one data directory, the
# upload-placement protocol against a fake balancer, and the checks of
# docker/ that need no Docker engine or Kubernetes cluster. Debian's nginx
# and kubectl (kubernetes-client) are in deps/debian-packages.txt; without
# them these tests cannot run, so configuring fails rather than skipping them.
find_program(HEATGEO_NGINX nginx PATHS /usr/sbin REQUIRED)
find_program(HEATGEO_KUBECTL kubectl REQUIRED)
find_program(HEATGEO_NODE node REQUIRED)
find_program(HEATGEO_NPM npm REQUIRED)
set(HEATGEO_PYTHON /usr/bin/python3)

# The Kubernetes API schemas the manifests are validated against: npm ci
# installs the pinned packages of schema/package-lock.json into the build
# tree, as web/CMakeLists.txt does for the viewer.
set(schema_deps ${CMAKE_CURRENT_BINARY_DIR}/schema)
file(MAKE_DIRECTORY ${schema_deps})
add_custom_command(
  OUTPUT ${schema_deps}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/schema/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/schema/package-lock.json ${schema_deps}
  COMMAND ${HEATGEO_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${schema_deps}/npm-ci.stamp
  WORKING_DIRECTORY ${schema_deps}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/schema/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/schema/package-lock.json
  COMMENT "npm ci (Kubernetes API schemas, pinned by tests/cluster/schema/package-lock.json)")
add_custom_target(heatgeo_k8s_schema ALL DEPENDS ${schema_deps}/npm-ci.stamp)

foreach(script test_cluster test_placement test_deploy_files test_k8s_manifests test_drain)
  add_test(NAME cluster_${script}
           COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(cluster_${script} PROPERTIES TIMEOUT 120 LABELS cluster
                       ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>;HEATGEO_KUBECTL=${HEATGEO_KUBECTL};HEATGEO_NODE=${HEATGEO_NODE};HEATGEO_K8S_SCHEMA_MODULES=${schema_deps}/node_modules")
endforeach()

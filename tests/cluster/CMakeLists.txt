# Cluster tests (issue 6), label `cluster`: nginx with docker/nginx.conf in
# front of three real heatgeo-server replicas sharing one data directory, the
# upload-placement protocol against a fake balancer, and the checks of
# docker/ that need no Docker engine. Debian's nginx is in
# deps/debian-packages.txt; without it these tests cannot run, so configuring
# fails rather than skipping them.
find_program(HEATGEO_NGINX nginx PATHS /usr/sbin REQUIRED)
set(HEATGEO_PYTHON /usr/bin/python3)
foreach(script test_cluster test_placement test_deploy_files)
  add_test(NAME cluster_${script}
           COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(cluster_${script} PROPERTIES TIMEOUT 120 LABELS cluster
                       ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>")
endforeach()

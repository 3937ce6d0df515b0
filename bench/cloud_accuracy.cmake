# Point-cloud accuracy (bench/cloud_accuracy.sh): clouds of mesh vertices
# against CGAL's exact geodesics on the mesh.
include(${CMAKE_SOURCE_DIR}/tests/cgal/oracle.cmake)
add_executable(bench_cloud_accuracy ${CMAKE_CURRENT_LIST_DIR}/bench_cloud_accuracy.cpp)
target_link_libraries(bench_cloud_accuracy PRIVATE heatgeo_core heatgeo_process heatgeo_cgal_oracle)
# A mesh's surface sampled uniformly as a cloud (heatgeo's exact method as truth).
add_executable(bench_cloud_resample ${CMAKE_CURRENT_LIST_DIR}/bench_cloud_resample.cpp)
target_link_libraries(bench_cloud_resample PRIVATE heatgeo_core heatgeo_process)

# bench_clouds: a point cloud's prepare time and bytes held beside the mesh
# over the same vertices (bench/clouds.sh writes docs/point-clouds.md's block).
add_executable(bench_clouds ${CMAKE_CURRENT_LIST_DIR}/bench_clouds.cpp)
target_link_libraries(bench_clouds PRIVATE heatgeo_core heatgeo_process)

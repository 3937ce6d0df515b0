# Core benchmarks: heatgeo beside CGAL's Heat_method_3 (and exact geodesics
# for accuracy) in the same run; bench_subdivide makes large real meshes.
# CGAL is GPL: it is linked here and in tests/cgal only.
include(${CMAKE_SOURCE_DIR}/tests/cgal/oracle.cmake)

add_executable(bench_core ${CMAKE_CURRENT_LIST_DIR}/bench_core.cpp)
target_link_libraries(bench_core PRIVATE heatgeo_core heatgeo_process heatgeo_cgal_oracle)

add_executable(bench_subdivide ${CMAKE_CURRENT_LIST_DIR}/subdivide.cpp)
target_link_libraries(bench_subdivide PRIVATE heatgeo_core)

# Distance tables per row beside single queries and CGAL, and the two
# closest-point indexes (Embree in the core, nanoflann here only).
add_executable(bench_table ${CMAKE_CURRENT_LIST_DIR}/bench_table.cpp)
target_link_libraries(bench_table PRIVATE heatgeo_core heatgeo_process heatgeo_cgal_oracle)

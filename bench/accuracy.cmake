# Accuracy benchmark (bench/accuracy.sh): heatgeo's variants and CGAL's heat method
# against exact geodesics.
include(${CMAKE_SOURCE_DIR}/tests/cgal/oracle.cmake)
add_executable(bench_accuracy ${CMAKE_CURRENT_LIST_DIR}/bench_accuracy.cpp)
target_link_libraries(bench_accuracy PRIVATE heatgeo_core heatgeo_process heatgeo_cgal_oracle)
# Exact geodesics against CGAL's exact method: speed and memory (bench/accuracy.sh).
add_executable(bench_exact ${CMAKE_CURRENT_LIST_DIR}/bench_exact.cpp)
target_link_libraries(bench_exact PRIVATE heatgeo_core heatgeo_process heatgeo_cgal_oracle)

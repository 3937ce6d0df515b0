# bench_io: read speed of every mesh reader on a ~1.6M-vertex mesh, against
# CGAL's readers (the peer) in the same run. Prints JSON lines.
add_executable(bench_io ${CMAKE_CURRENT_LIST_DIR}/bench_io.cpp)
target_link_libraries(bench_io PRIVATE heatgeo_core CGAL::CGAL)

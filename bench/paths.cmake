# Path timing (bench/paths.sh): 1, 10 and 100 targets per distance query.
add_executable(bench_paths ${CMAKE_CURRENT_LIST_DIR}/bench_paths.cpp)
target_link_libraries(bench_paths PRIVATE heatgeo_core heatgeo_process)

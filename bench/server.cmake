# Server benchmark: bench/server_load.sh drives heatgeo-server with
# wrk; bench_server_core writes the meshes and measures the core's own
# per-query time in the same run, the baseline of the latency targets.
add_executable(bench_server_core ${CMAKE_CURRENT_LIST_DIR}/bench_server_core.cpp)
target_link_libraries(bench_server_core PRIVATE heatgeo_core heatgeo_process)

if(TARGET heatgeo-server)
  add_custom_target(bench_server
    COMMAND ${CMAKE_CURRENT_LIST_DIR}/server_load.sh
            --server $<TARGET_FILE:heatgeo-server> --core $<TARGET_FILE:bench_server_core>
            --out ${CMAKE_SOURCE_DIR}/bench/out
    DEPENDS heatgeo-server bench_server_core
    USES_TERMINAL
    COMMENT "wrk load test of heatgeo-server (bench/server_load.sh)")
endif()

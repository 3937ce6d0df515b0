# Benchmarks: each area keeps its own targets in a file of its own.
include(${CMAKE_CURRENT_SOURCE_DIR}/core.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/io.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/server.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/accuracy.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/paths.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/clouds.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/cloud_accuracy.cmake OPTIONAL)

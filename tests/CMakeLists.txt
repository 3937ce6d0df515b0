# The real meshes from libcgal-demo, extracted once into the build tree.
set(HEATGEO_MESH_DIR ${CMAKE_BINARY_DIR}/meshes)
execute_process(COMMAND ${CMAKE_SOURCE_DIR}/scripts/cgal-meshes.sh ${HEATGEO_MESH_DIR}
                RESULT_VARIABLE mesh_rc)
if(NOT mesh_rc EQUAL 0)
  message(FATAL_ERROR "could not extract the libcgal-demo meshes (is libcgal-demo installed?)")
endif()

# CTest labels: every test carries its folder's name (core, io, cgal, server,
# cluster, browser), so a stage runs a set of folders with `ctest -L`. Tests
# that exercise threads also carry `concurrency`; the ThreadSanitizer stage of
# scripts/test.sh runs those. They are named here by GoogleTest name
# ("Suite.Test", matched as regular expressions), so a case joins the label
# when it lands in any file, and a pattern that matches nothing is harmless.
set(HEATGEO_CONCURRENCY_TESTS
  # tests/core/test_work_pool.cpp: the work-matrix pool shared by queries.
  "^(WorkPool|PooledMatrix|AlignedDoubles)\\."
  # The server's slots, thread budget, fair queues, prepare pool, registry,
  # single flight and solver cache.
  "^[A-Za-z]*(Slots|Budget|Fair[A-Za-z]*|Pool|Registry|SingleFlight|Cache)\\."
  # tests/core/test_threads.cpp, the threaded cases of test_cholesky.cpp and
  # any other case about threads, fork-join or concurrent queries.
  "[Tt]hread" "[Pp]arallel" "ForkJoin" "[Cc]oncurren")
list(JOIN HEATGEO_CONCURRENCY_TESTS "|" HEATGEO_CONCURRENCY_REGEX)
# Every test of an executable named for threads (test_core_threads) carries
# it too. Built by the ThreadSanitizer stage: every test executable of the
# folders whose tests the label can name (core, server).
add_custom_target(heatgeo_concurrency_tests)

include(GoogleTest)

# test_main.cpp, compiled once for every executable that takes it.
add_library(heatgeo_test_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
target_link_libraries(heatgeo_test_main PRIVATE GTest::gtest heatgeo_process)

# One precompiled header for every test executable (HEATGEO_PCH), built once
# here and reused by each: GoogleTest, Eigen's core and the standard library.
if(HEATGEO_PCH)
  add_library(heatgeo_test_pch OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/pch.cpp)
  target_link_libraries(heatgeo_test_pch PRIVATE GTest::gtest Eigen3::Eigen)
  target_precompile_headers(heatgeo_test_pch PRIVATE <algorithm> <cmath> <string> <vector>
                            <gtest/gtest.h> <Eigen/Core>)
endif()

# heatgeo_add_test(NAME SOURCES... [LIBS ...] [TIMEOUT s] [NO_PROCESS_INIT]) —
# one GoogleTest executable registered test by test with CTest, labelled as
# described above. Its main() calls initProcessThreading() first
# (test_main.cpp), as heatgeo's programs do; with NO_PROCESS_INIT it is
# GoogleTest's own, as in a program that embeds the core without that set-up.
function(heatgeo_add_test name)
  cmake_parse_arguments(arg "NO_PROCESS_INIT" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  if(HEATGEO_PCH)
    target_precompile_headers(${name} REUSE_FROM heatgeo_test_pch)
  endif()
  if(arg_NO_PROCESS_INIT)
    target_link_libraries(${name} PRIVATE GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE heatgeo_test_main heatgeo_process)
  endif()
  target_link_libraries(${name} PRIVATE heatgeo_core GTest::gtest ${arg_LIBS})
  target_compile_definitions(${name} PRIVATE HEATGEO_MESH_DIR="${HEATGEO_MESH_DIR}"
                                             HEATGEO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  get_filename_component(area "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_LIST ${name}_TESTS
                       PROPERTIES TIMEOUT ${arg_TIMEOUT} LABELS ${area})
  # Runs in CTest after the discovered tests are defined (TEST_LIST names
  # them); empty when the executable is not built, so nothing is labelled.
  set(concurrency_regex "${HEATGEO_CONCURRENCY_REGEX}")
  if(name MATCHES "thread")
    set(concurrency_regex ".")
  endif()
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(CONFIGURE OUTPUT "${script}" @ONLY CONTENT [=[
foreach(test IN LISTS @name@_TESTS)
  if(test MATCHES [==[@concurrency_regex@]==])
    set_tests_properties("${test}" PROPERTIES LABELS "@area@;concurrency")
  endif()
endforeach()
]=])
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  if(area MATCHES "^(core|server)$")
    add_dependencies(heatgeo_concurrency_tests ${name})
  endif()
endfunction()

foreach(area core io cgal cli server clients cluster browser contract)
  if(area MATCHES "^(server|clients|cluster)$" AND NOT TARGET heatgeo-server)
    continue()  # configured without the server (-DHEATGEO_BUILD_SERVER=OFF)
  endif()
  if(area MATCHES "^(browser|contract)$" AND NOT TARGET heatgeo_web)
    continue()  # configured without the viewer (-DHEATGEO_BUILD_WEB=OFF)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# The real meshes from libcgal-demo, extracted once into the build tree.
set(HEATGEO_MESH_DIR ${CMAKE_BINARY_DIR}/meshes)
execute_process(COMMAND ${CMAKE_SOURCE_DIR}/scripts/cgal-meshes.sh ${HEATGEO_MESH_DIR}
                RESULT_VARIABLE mesh_rc)
if(NOT mesh_rc EQUAL 0)
  message(FATAL_ERROR "could not extract the libcgal-demo meshes (is libcgal-demo installed?)")
endif()

include(GoogleTest)

# heatgeo_add_test(NAME SOURCES... [LIBS ...] [NO_PROCESS_INIT]) — one
# GoogleTest executable registered test by test with CTest. Its main() calls
# initProcessThreading() first (test_main.cpp), as heatgeo's programs do;
# with NO_PROCESS_INIT it is GoogleTest's own, as in a program that embeds
# the core without that set-up.
function(heatgeo_add_test name)
  cmake_parse_arguments(arg "NO_PROCESS_INIT" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  if(arg_NO_PROCESS_INIT)
    target_link_libraries(${name} PRIVATE GTest::gtest_main)
  else()
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/test_main.cpp)
    target_link_libraries(${name} PRIVATE heatgeo_process)
  endif()
  target_link_libraries(${name} PRIVATE heatgeo_core GTest::gtest ${arg_LIBS})
  target_compile_definitions(${name} PRIVATE HEATGEO_MESH_DIR="${HEATGEO_MESH_DIR}"
                                             HEATGEO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT})
endfunction()

foreach(area core io cgal server cluster browser)
  if(area MATCHES "^(server|cluster)$" AND NOT TARGET heatgeo-server)
    continue()  # configured without the server (-DHEATGEO_BUILD_SERVER=OFF)
  endif()
  if(area STREQUAL "browser" AND NOT TARGET heatgeo_web)
    continue()  # configured without the viewer (-DHEATGEO_BUILD_WEB=OFF)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

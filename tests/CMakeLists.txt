# The real meshes from libcgal-demo, extracted once into the build tree.
set(HEATGEO_MESH_DIR ${CMAKE_BINARY_DIR}/meshes)
execute_process(COMMAND ${CMAKE_SOURCE_DIR}/scripts/cgal-meshes.sh ${HEATGEO_MESH_DIR}
                RESULT_VARIABLE mesh_rc)
if(NOT mesh_rc EQUAL 0)
  message(FATAL_ERROR "could not extract the libcgal-demo meshes (is libcgal-demo installed?)")
endif()

include(GoogleTest)

# heatgeo_add_test(NAME SOURCES... [LIBS ...]) — one GoogleTest executable
# registered test by test with CTest.
function(heatgeo_add_test name)
  cmake_parse_arguments(arg "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE heatgeo_core GTest::gtest GTest::gtest_main ${arg_LIBS})
  target_compile_definitions(${name} PRIVATE HEATGEO_MESH_DIR="${HEATGEO_MESH_DIR}"
                                             HEATGEO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT})
endfunction()

foreach(area core io cgal server clients cluster browser contract)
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

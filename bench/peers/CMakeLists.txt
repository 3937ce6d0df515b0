# geometry-central's point-cloud heat solver as a peer (bench/clouds-peer.sh):
# a project of its own, configured with GC_SRC pointing at a geometry-central
# source checkout; not part of heatgeo's build.
cmake_minimum_required(VERSION 3.16)
project(heatgeo_gc_peer CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT GC_SRC OR NOT EXISTS "${GC_SRC}/include/geometrycentral")
  message(FATAL_ERROR "set GC_SRC to a geometry-central source tree (got '${GC_SRC}')")
endif()
add_subdirectory(${GC_SRC} geometry-central EXCLUDE_FROM_ALL)
add_executable(gc_cloud gc_cloud.cpp)
target_link_libraries(gc_cloud PRIVATE geometry-central)

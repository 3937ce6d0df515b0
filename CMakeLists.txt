cmake_minimum_required(VERSION 3.25)
project(heatgeo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

# HEATGEO_SANITIZE: OFF, `address` (AddressSanitizer + UBSan; ON means the
# same) or `thread` (ThreadSanitizer). scripts/test.sh runs both, with the
# runtime options and suppressions of tests/sanitizers/.
set(HEATGEO_SANITIZE OFF CACHE STRING "Sanitizers: OFF, address (ASan + UBSan; ON) or thread (TSan)")
set_property(CACHE HEATGEO_SANITIZE PROPERTY STRINGS OFF address thread)
option(HEATGEO_BUILD_TESTS "Build the test suite" ON)
option(HEATGEO_BUILD_BENCH "Build the benchmarks (needs CGAL)" ON)
option(HEATGEO_BUILD_SERVER "Build the HTTP server" ON)
option(HEATGEO_WITH_CGAL "Build the tests that compare against CGAL" ON)
option(HEATGEO_BUILD_WEB "Build the web viewer (needs node and npm)" ON)
# Precompiled headers for the libraries' and tests' common includes (the
# standard library, Eigen, GoogleTest, nlohmann-json, spdlog): parsed once
# per target instead of once per file. With ccache, set
# CCACHE_SLOPPINESS=pch_defines,time_macros or turn this off.
option(HEATGEO_PCH "Precompile the common headers" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
string(TOLOWER "${HEATGEO_SANITIZE}" sanitize)
if(sanitize MATCHES "^(address|on|yes|true|y|1)$")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(sanitize STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT sanitize MATCHES "^(off|no|false|n|0|)$")
  message(FATAL_ERROR "HEATGEO_SANITIZE=${HEATGEO_SANITIZE}: expected OFF, address (or ON) or thread")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CHOLMOD REQUIRED)
find_package(METIS REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(cli)
# The web viewer's built files; the server serves them from here when it
# runs from the build tree.
set(HEATGEO_WEB_DIST ${CMAKE_BINARY_DIR}/web/dist)
if(HEATGEO_BUILD_SERVER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
  if(HEATGEO_BUILD_WEB)
    add_subdirectory(web)
  endif()
endif()

if(HEATGEO_WITH_CGAL)
  find_package(CGAL QUIET)
  if(NOT CGAL_FOUND)
    message(WARNING "CGAL not found: the CGAL comparison tests and the benchmarks are off")
    set(HEATGEO_WITH_CGAL OFF)
  endif()
endif()

if(HEATGEO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HEATGEO_BUILD_BENCH AND HEATGEO_WITH_CGAL)
  add_subdirectory(bench)
endif()

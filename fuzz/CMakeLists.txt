# libFuzzer targets for the mesh readers: a configure of its own, because they
# need clang (-fsanitize=fuzzer) while the main build uses g++. The reader
# sources are compiled straight in, so neither CHOLMOD nor Eigen is needed.
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
# scripts/fuzz.sh does this and runs every target.
cmake_minimum_required(VERSION 3.25)
project(heatgeo_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang++ (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(root ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The readers, instrumented for coverage but without libFuzzer's main.
add_library(heatgeo_io_fuzz STATIC
  ${root}/core/src/io.cpp
  ${root}/core/src/io_off.cpp
  ${root}/core/src/io_obj.cpp
  ${root}/core/src/io_ply.cpp
  ${root}/core/src/io_stl.cpp
  ${root}/core/src/io_json.cpp
  ${root}/core/src/io_raw.cpp
  ${root}/core/src/io_xyz.cpp)
target_include_directories(heatgeo_io_fuzz PUBLIC ${root}/core/include PRIVATE ${root}/core/src)
target_compile_options(heatgeo_io_fuzz PUBLIC ${sanitizers} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(heatgeo_io_fuzz PUBLIC -fsanitize=address,undefined)

foreach(format off obj ply stl json raw xyz auto)
  add_executable(fuzz_${format} fuzz_${format}.cpp)
  target_link_libraries(fuzz_${format} PRIVATE heatgeo_io_fuzz)
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
endforeach()

# heatgeo-server: the HTTP service over the core. Layers, one direction:
# http_server.cpp (the only file that serves with httplib.h) → service (the
# route table's dispatcher) → upload/query/admin services (typed requests →
# responses) → registry/cache/storage/fairness (domain errors) → core.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(ZLIB REQUIRED)

add_library(heatgeo_server_lib
  src/admin_service.cpp
  src/api_error.cpp
  src/auth.cpp
  src/config.cpp
  src/codec.cpp
  src/file_io.cpp
  src/json_out.cpp
  src/mesh_id.cpp
  src/query_service.cpp
  src/exact_query.cpp
  src/path_service.cpp
  src/table_service.cpp
  src/responses.cpp
  src/route_table.cpp
  src/service_context.cpp
  src/upload_service.cpp
  src/storage.cpp
  src/solver_cache.cpp
  src/registry.cpp
  src/prepare_status.cpp
  src/background_jobs.cpp
  src/mesh_record.cpp
  src/namespaces.cpp
  src/quota.cpp
  src/fairness.cpp
  src/metrics.cpp
  src/requests.cpp
  src/service.cpp
  src/static_files.cpp
)
target_include_directories(heatgeo_server_lib PUBLIC include)
if(HEATGEO_PCH)
  target_precompile_headers(heatgeo_server_lib PRIVATE <algorithm> <string> <vector>
                            <nlohmann/json.hpp> <spdlog/spdlog.h>)
endif()
target_link_libraries(heatgeo_server_lib
  PUBLIC heatgeo_core nlohmann_json::nlohmann_json spdlog::spdlog prometheus-cpp::core
  PRIVATE CLI11::CLI11 OpenSSL::Crypto ZLIB::ZLIB Threads::Threads)
target_compile_definitions(heatgeo_server_lib PRIVATE
  HEATGEO_OPENAPI_PATH="${CMAKE_SOURCE_DIR}/proto/openapi.yaml"
  HEATGEO_BUILD_WEB_ROOT="${HEATGEO_WEB_DIST}")

# The OpenAPI document is served from the binary itself so GET
# /v1/openapi.yaml never depends on the working directory.
set(HEATGEO_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_embedded.cpp)
add_custom_command(
  OUTPUT ${HEATGEO_OPENAPI_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_SOURCE_DIR}/proto/openapi.yaml
          -DOUTPUT=${HEATGEO_OPENAPI_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${CMAKE_SOURCE_DIR}/proto/openapi.yaml ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding proto/openapi.yaml")
target_sources(heatgeo_server_lib PRIVATE ${HEATGEO_OPENAPI_CPP})

add_executable(heatgeo-server src/main.cpp src/http_server.cpp)
target_link_libraries(heatgeo-server PRIVATE heatgeo_server_lib heatgeo_process PkgConfig::HTTPLIB
                                             Threads::Threads)
install(TARGETS heatgeo-server RUNTIME DESTINATION bin)

# Sanitizer builds: the server's own code (HTTP, JSON, bookkeeping; no
# numerics) at -O0, which halves the compile time of its template-heavy
# files; the core it calls keeps the build's optimization.
if(NOT sanitize MATCHES "^(off|no|false|n|0|)$")
  target_compile_options(heatgeo_server_lib PRIVATE -O0)
  target_compile_options(heatgeo-server PRIVATE -O0)
endif()

# Server tests. Unit tests of heatgeo_server_lib, then the real
# binary over HTTP: C++ against the core, Python for the API contract
# (python3-jsonschema on real responses), durability and the README's curl
# examples. Debian's /usr/bin/python3 has jsonschema and yaml.
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# `ctest -L server` runs every test of this directory.
set_property(DIRECTORY PROPERTY LABELS server)

heatgeo_add_test(test_server_unit SOURCES test_server_unit.cpp LIBS heatgeo_server_lib ZLIB::ZLIB
                 TIMEOUT 60)

heatgeo_add_test(test_auth_unit SOURCES test_auth_unit.cpp LIBS heatgeo_server_lib TIMEOUT 60)
heatgeo_add_test(test_async_unit SOURCES test_async_unit.cpp LIBS heatgeo_server_lib TIMEOUT 60)
heatgeo_add_test(test_openapi_routes SOURCES test_openapi_routes.cpp LIBS heatgeo_server_lib)
heatgeo_add_test(test_table_stream SOURCES test_table_stream.cpp LIBS heatgeo_server_lib)

heatgeo_add_test(test_server_layers SOURCES test_server_layers.cpp LIBS heatgeo_server_lib
                 TIMEOUT 60)

heatgeo_add_test(test_server_core_equality SOURCES test_core_equality.cpp
                 LIBS nlohmann_json::nlohmann_json TIMEOUT 120)
target_compile_definitions(test_server_core_equality PRIVATE
                           HEATGEO_SERVER_BIN="$<TARGET_FILE:heatgeo-server>")
add_dependencies(test_server_core_equality heatgeo-server)

set(HEATGEO_PYTHON /usr/bin/python3)
foreach(script test_api test_contract test_durability test_static test_path test_point_cloud_api
               test_nearest_table test_exact_table)
  add_test(NAME server_${script}
           COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${script}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(server_${script} PROPERTIES TIMEOUT 150 LABELS server
                       ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>")
endforeach()
# Keys, namespaces, quotas, reload, HTTPS, keygen.
add_test(NAME server_test_auth
         COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_auth.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(server_test_auth PROPERTIES TIMEOUT 150 LABELS server
                     ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>;HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>")
# Asynchronous uploads, a 1M-vertex mesh among them: about 30 s in the
# Release build, too slow for the sanitizer stage (label slow).
add_test(NAME server_test_async
         COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_async.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(server_test_async PROPERTIES TIMEOUT 240 LABELS "server;slow"
                     ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>;HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>")
add_test(NAME server_readme_curl
         COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme_curl.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(server_readme_curl PROPERTIES TIMEOUT 60 LABELS server
                     ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>")
# "method": "exact" on /distance and the method every response reports.
heatgeo_add_test(test_server_exact SOURCES test_exact_query.cpp LIBS heatgeo_server_lib TIMEOUT 60)
# `heatgeo nearest` and `heatgeo table`.
add_test(NAME cli_nearest_table
         COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_tables.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli_nearest_table PROPERTIES TIMEOUT 60 LABELS server
                     ENVIRONMENT "HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>")

# The clients in clients/ against the real server.
set(HEATGEO_PYTHON /usr/bin/python3)
add_test(NAME client_python
         COMMAND ${HEATGEO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_python_client.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(client_python PROPERTIES TIMEOUT 120 LABELS "server;clients"
                     ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>")
find_program(HEATGEO_NODE_FOR_CLIENTS node REQUIRED)
add_test(NAME client_js
         COMMAND ${HEATGEO_NODE_FOR_CLIENTS} --test ${CMAKE_CURRENT_SOURCE_DIR}/test_js_client.mjs
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(client_js PROPERTIES TIMEOUT 120 LABELS "server;clients"
                     ENVIRONMENT "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>")

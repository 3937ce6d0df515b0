# The command line program: progress on a terminal, none otherwise.
add_test(NAME cli_test_progress
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_progress.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(cli_test_progress PROPERTIES TIMEOUT 120 LABELS cli
                     ENVIRONMENT "HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>")

# Browser tests, and the installed layout: Debian's chromium driven by playwright-core (from
# web/package-lock.json, installed by npm ci into the build tree) against the
# real heatgeo-server serving the built viewer. Each test starts its own
# server on a free port with a temporary data directory.
set(browser_env
  "HEATGEO_SERVER_BIN=$<TARGET_FILE:heatgeo-server>"
  "HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>"
  "NODE_PATH=${HEATGEO_NODE_MODULES}"
  # The README's picture (docs/viewer.png is a copy of it).
  "HEATGEO_SCREENSHOT=${CMAKE_CURRENT_BINARY_DIR}/viewer.png"
  "HEATGEO_BUILD_DIR=${CMAKE_BINARY_DIR}"
  "HEATGEO_WEB_DIST=${HEATGEO_WEB_DIST}")
foreach(name viewer cors auth install cloud)
  add_test(NAME browser_${name}
           COMMAND ${HEATGEO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.test.js
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser_${name} PROPERTIES TIMEOUT 120 LABELS browser ENVIRONMENT "${browser_env}")
endforeach()

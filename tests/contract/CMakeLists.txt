# proto/openapi.yaml checked by a standard validator, a linter and generated
# TypeScript types compiled against the clients (check.mjs). The tools are
# pinned by package-lock.json and installed by npm ci into the build tree.
set(deps ${CMAKE_CURRENT_BINARY_DIR}/deps)
file(MAKE_DIRECTORY ${deps})
add_custom_command(
  OUTPUT ${deps}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${deps}
  COMMAND ${HEATGEO_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${deps}/npm-ci.stamp
  WORKING_DIRECTORY ${deps}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "npm ci (contract checks: swagger-parser, redocly, openapi-typescript, typescript)")
add_custom_target(heatgeo_contract_tools ALL DEPENDS ${deps}/npm-ci.stamp)

add_test(NAME contract_openapi
         COMMAND ${HEATGEO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/check.mjs ${deps}/node_modules
                 ${CMAKE_CURRENT_BINARY_DIR}/work
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(contract_openapi PROPERTIES TIMEOUT 120 LABELS "contract")

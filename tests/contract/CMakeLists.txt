# proto/openapi.yaml checked by a standard validator, a linter and generated
# TypeScript types compiled against the clients (check.mjs). The tools are
# pinned by package-lock.json and installed by npm ci into the build tree.
set(deps ${CMAKE_CURRENT_BINARY_DIR}/deps)
include(NpmCi)
heatgeo_npm_ci(TARGET heatgeo_contract_tools PACKAGE_DIR ${CMAKE_CURRENT_SOURCE_DIR} OUT_DIR ${deps}
               COMMENT "npm ci (contract checks: swagger-parser, redocly, openapi-typescript, typescript)")

add_test(NAME contract_openapi
         COMMAND ${HEATGEO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/check.mjs ${deps}/node_modules
                 ${CMAKE_CURRENT_BINARY_DIR}/work
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(contract_openapi PROPERTIES TIMEOUT 120 LABELS "contract")

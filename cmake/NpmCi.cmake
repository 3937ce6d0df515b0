# heatgeo_npm_ci(TARGET <name> PACKAGE_DIR <dir> OUT_DIR <dir> COMMENT <text>)
# Installs the pinned packages of <dir>/package.json and package-lock.json
# with `npm ci` into <OUT_DIR>/node_modules, in the build tree, so the source
# tree stays clean and several build folders do not collide. Runs again only
# when either file changes; <name> is a target (part of `all`) that others
# can depend on.
function(heatgeo_npm_ci)
  cmake_parse_arguments(arg "" "TARGET;PACKAGE_DIR;OUT_DIR;COMMENT" "" ${ARGN})
  find_program(HEATGEO_NPM npm REQUIRED)
  file(MAKE_DIRECTORY ${arg_OUT_DIR})
  add_custom_command(
    OUTPUT ${arg_OUT_DIR}/npm-ci.stamp
    COMMAND ${CMAKE_COMMAND} -E copy ${arg_PACKAGE_DIR}/package.json
            ${arg_PACKAGE_DIR}/package-lock.json ${arg_OUT_DIR}
    COMMAND ${HEATGEO_NPM} ci --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${arg_OUT_DIR}/npm-ci.stamp
    WORKING_DIRECTORY ${arg_OUT_DIR}
    DEPENDS ${arg_PACKAGE_DIR}/package.json ${arg_PACKAGE_DIR}/package-lock.json
    COMMENT "${arg_COMMENT}")
  add_custom_target(${arg_TARGET} ALL DEPENDS ${arg_OUT_DIR}/npm-ci.stamp)
endfunction()

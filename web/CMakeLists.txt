# The web viewer (docs/viewer.md): static files plus three.js, copied into
# ${HEATGEO_WEB_DIST} by build.mjs, no bundler. npm ci installs the pinned
# packages of package-lock.json into the build tree (web/deps/node_modules),
# so the source tree stays clean and several build folders do not collide.
find_program(HEATGEO_NODE node REQUIRED)
find_program(HEATGEO_NPM npm REQUIRED)

set(deps ${CMAKE_CURRENT_BINARY_DIR}/deps)
set(HEATGEO_NODE_MODULES ${deps}/node_modules CACHE INTERNAL "the viewer's installed npm packages")
include(NpmCi)
heatgeo_npm_ci(TARGET heatgeo_web_packages PACKAGE_DIR ${CMAKE_CURRENT_SOURCE_DIR} OUT_DIR ${deps}
               COMMENT "npm ci (web viewer packages, pinned by web/package-lock.json)")

file(GLOB web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/dist.stamp
  COMMAND ${HEATGEO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs --modules ${deps}/node_modules
          --out ${HEATGEO_WEB_DIST}
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/dist.stamp
  DEPENDS ${deps}/npm-ci.stamp ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${web_sources}
          ${CMAKE_SOURCE_DIR}/clients/js/heatgeo.js
  COMMENT "Building the web viewer into ${HEATGEO_WEB_DIST}")
add_custom_target(heatgeo_web ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/dist.stamp)

install(DIRECTORY ${HEATGEO_WEB_DIST}/ DESTINATION share/heatgeo/web)

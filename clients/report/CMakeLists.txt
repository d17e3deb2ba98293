# libservotune_report: `servotune report`'s self-contained HTML pages (DESIGN.md §7, issue 17).
#
# The plotting library comes from the npm registry, declared and locked in package.json /
# package-lock.json here: `npm ci` runs at build time into a cache keyed by the lock file's hash
# ($SERVOTUNE_NPM_CACHE, default ~/.cache/servotune/npm), so it runs once per lock file per machine
# (npm_ci.cmake). The library and the page's own script and style are embedded in the binary
# (report_assets.S.in), so a page written by the CLI needs nothing beside it and opens offline.
set(REPORT_NPM_CACHE "$ENV{SERVOTUNE_NPM_CACHE}")
if(NOT REPORT_NPM_CACHE)
  if(DEFINED ENV{XDG_CACHE_HOME} AND NOT "$ENV{XDG_CACHE_HOME}" STREQUAL "")
    set(REPORT_NPM_CACHE "$ENV{XDG_CACHE_HOME}/servotune/npm")
  else()
    set(REPORT_NPM_CACHE "$ENV{HOME}/.cache/servotune/npm")
  endif()
endif()
set(REPORT_ASSETS ${CMAKE_CURRENT_BINARY_DIR}/assets)
# Where the tests find playwright-core (a symlink into the cache).
set(SERVOTUNE_REPORT_NODE_MODULES ${REPORT_ASSETS}/node_modules CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${REPORT_ASSETS}/npm.stamp ${REPORT_ASSETS}/plotly-basic.min.js
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DCACHE_ROOT=${REPORT_NPM_CACHE} -DBUILD_DIR=${REPORT_ASSETS}
          -DSTAMP=${REPORT_ASSETS}/npm.stamp -P ${CMAKE_CURRENT_SOURCE_DIR}/npm_ci.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
          ${CMAKE_CURRENT_SOURCE_DIR}/npm_ci.cmake
  COMMENT "report: npm dependencies (cached by package-lock.json)")
add_custom_target(servotune_report_npm DEPENDS ${REPORT_ASSETS}/npm.stamp)

enable_language(ASM)
configure_file(report_assets.S.in ${CMAKE_CURRENT_BINARY_DIR}/report_assets.S @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/report_assets.S PROPERTIES
  OBJECT_DEPENDS "${REPORT_ASSETS}/plotly-basic.min.js;${CMAKE_CURRENT_SOURCE_DIR}/page/report.js;${CMAKE_CURRENT_SOURCE_DIR}/page/report.css")

file(GLOB REPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servotune_report STATIC ${REPORT_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/report_assets.S)
add_dependencies(servotune_report servotune_report_npm)
target_include_directories(servotune_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_report PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${SERVOTUNE_WARNINGS}>)
target_link_libraries(servotune_report PUBLIC servotune_sdk servotune_formats)

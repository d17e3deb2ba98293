# Installs clients/report's npm dependencies (package-lock.json, `npm ci` from the registry) into a
# cache keyed by the lock file's SHA-256, the way ccache keys objects: a lock file that did not
# change is never installed twice, across build trees, worktrees and fresh clones on one machine.
# Then links the build tree's node_modules to the cache entry and copies the page's plotting
# library next to it.
#
#   cmake -DSOURCE_DIR=... -DCACHE_ROOT=... -DBUILD_DIR=... -DSTAMP=... -P npm_ci.cmake
cmake_minimum_required(VERSION 3.25)

file(SHA256 ${SOURCE_DIR}/package-lock.json lock_hash)
set(entry ${CACHE_ROOT}/${lock_hash})

if(NOT EXISTS ${entry}/complete)
  find_program(NPM npm)
  if(NOT NPM)
    message(FATAL_ERROR "npm is needed to build the report pages (bash deploy/install-deps.sh)")
  endif()
  string(RANDOM LENGTH 8 suffix)
  set(work ${entry}.partial-${suffix})
  file(MAKE_DIRECTORY ${work})
  file(COPY ${SOURCE_DIR}/package.json ${SOURCE_DIR}/package-lock.json DESTINATION ${work})
  message(STATUS "npm ci (clients/report, lock ${lock_hash}) into ${entry}")
  execute_process(
    COMMAND ${NPM} ci --no-audit --no-fund --ignore-scripts --prefer-offline
    WORKING_DIRECTORY ${work}
    RESULT_VARIABLE npm_result)
  if(NOT npm_result EQUAL 0)
    file(REMOVE_RECURSE ${work})
    message(FATAL_ERROR "npm ci failed (${npm_result}): the npm registry must be reachable once "
                        "per package-lock.json")
  endif()
  file(TOUCH ${work}/complete)
  # Another build may have finished the same entry meanwhile: keep the first.
  if(EXISTS ${entry}/complete)
    file(REMOVE_RECURSE ${work})
  else()
    file(REMOVE_RECURSE ${entry})
    file(RENAME ${work} ${entry})
  endif()
endif()

file(MAKE_DIRECTORY ${BUILD_DIR})
file(REMOVE ${BUILD_DIR}/node_modules)
file(CREATE_LINK ${entry}/node_modules ${BUILD_DIR}/node_modules SYMBOLIC)
file(COPY_FILE ${entry}/node_modules/plotly.js-basic-dist-min/plotly-basic.min.js
     ${BUILD_DIR}/plotly-basic.min.js ONLY_IF_DIFFERENT)
file(TOUCH ${STAMP})

cmake_minimum_required(VERSION 3.25)
project(servotune VERSION 0.1.0 LANGUAGES C CXX)

option(SERVOTUNE_WITH_IPOPT "Build the Ipopt solver backend" ON)
option(SERVOTUNE_BENCH "Build the benchmarks in tests/bench" ON)
option(SERVOTUNE_TESTS "Build the tests" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings for our own targets only (generated protobuf/idlc code is built without them), and as
# errors unless SERVOTUNE_WERROR is OFF (CI builds with the default).
option(SERVOTUNE_WERROR "Treat compile warnings in servotune's own targets as errors" ON)
set(SERVOTUNE_WARNINGS -Wall -Wextra -Wpedantic)
if(SERVOTUNE_WERROR)
  list(APPEND SERVOTUNE_WARNINGS -Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# CHOLMOD (SuiteSparse) ships no CMake config on Debian 12.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(servotune_cholmod INTERFACE)
target_include_directories(servotune_cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(servotune_cholmod INTERFACE ${CHOLMOD_LIBRARY})

if(SERVOTUNE_WITH_IPOPT)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
endif()

find_package(CycloneDDS REQUIRED)
find_package(SQLite3 REQUIRED)

if(SERVOTUNE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Where every plugin shared library lands, so the CLI and the server find them without configuration.
set(SERVOTUNE_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins/lib)
file(MAKE_DIRECTORY ${SERVOTUNE_PLUGIN_DIR})
# Test-only plugins (tests/plugins) live apart, so a server on the defaults does not offer them;
# tests use the plugin path "<product>:<test>".
set(SERVOTUNE_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins/lib)
set(SERVOTUNE_TEST_PLUGIN_PATH ${SERVOTUNE_PLUGIN_DIR}:${SERVOTUNE_TEST_PLUGIN_DIR})

# servotune_plugin(<name> SOURCES ... [LIBS ...] [OUTPUT_DIR dir]): a dlopen-able plugin library
# named servotune_<name>.so, in the plugin directory unless OUTPUT_DIR says otherwise.
function(servotune_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIR" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR ${SERVOTUNE_PLUGIN_DIR})
  endif()
  add_library(servotune_plugin_${name} MODULE ${ARG_SOURCES})
  target_compile_options(servotune_plugin_${name} PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(servotune_plugin_${name} PRIVATE servotune_sdk ${ARG_LIBS})
  set_target_properties(servotune_plugin_${name} PROPERTIES
    PREFIX "" OUTPUT_NAME "servotune_${name}"
    LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIR}
    CXX_VISIBILITY_PRESET hidden)
endfunction()

add_subdirectory(idl)
add_subdirectory(plugins)
add_subdirectory(server)
add_subdirectory(clients)
if(SERVOTUNE_TESTS)
  add_subdirectory(tests)
endif()

# The server, its worker and the bus know no control maths (DESIGN.md §1): a link to the numerical
# sdk, Eigen, CHOLMOD or Ipopt from any of them fails here.
include(cmake/layering.cmake)
servotune_check_layering(servotuned servotune-worker servotune_daemon servotune_bus
  servotune_bus_messages servotune_job_store servotune_worker_pool servotune_worker_protocol
  servotune_plugin_host servotune_core)

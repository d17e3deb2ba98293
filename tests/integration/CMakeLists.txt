# Integration tests: servotuned, servotune-worker and the servotune CLI as real processes on a
# loopback Cyclone DDS domain of their own per test (harness.h).
add_library(servotune_integration_harness STATIC harness.cc)
target_compile_options(servotune_integration_harness PRIVATE ${SERVOTUNE_WARNINGS})
target_compile_definitions(servotune_integration_harness PRIVATE
  SERVOTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
  SERVOTUNE_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_PATH}"
    SERVOTUNE_TEST_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_DIR}")

servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/bus_integration_test.cc
  servotune_integration_harness servotune_bus servotune_job_store)
target_include_directories(bus_integration_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The processes under test.
set(SERVOTUNE_INTEGRATION_DEPS servotuned servotune-worker servotune
  servotune_plugin_test_sleep servotune_plugin_test_crash servotune_plugin_test_noop)
if(TARGET servotune_plugin_analysis)
  list(APPEND SERVOTUNE_INTEGRATION_DEPS servotune_plugin_analysis)
endif()
add_dependencies(bus_integration_test ${SERVOTUNE_INTEGRATION_DEPS})

# The dispatcher against a real job store and worker pool (no bus).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/dispatcher_test.cc
  servotune_integration_harness servotune_daemon)
target_include_directories(dispatcher_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(dispatcher_test servotune-worker servotune_plugin_test_sleep servotune_plugin_test_noop)

# The dispatcher's queue of accepted requests (no processes).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/job_queue_test.cc servotune_daemon)

# servotuned's configuration file.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/server_config_test.cc
  servotune_integration_harness servotune_daemon)
target_include_directories(server_config_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# bus_bench: round trip next to ddsperf, throughput, 7 MB requests against a real servotuned (not run
# by ctest; see its header).
if(SERVOTUNE_BENCH)
  add_executable(bus_bench bus_bench.cc)
  target_compile_options(bus_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(bus_bench PRIVATE servotune_integration_harness servotune_bus servotune_proto)
  target_compile_definitions(bus_bench PRIVATE SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(bus_bench ${SERVOTUNE_INTEGRATION_DEPS})
endif()

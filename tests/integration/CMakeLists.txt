# Integration tests: servotuned, servotune-worker and the servotune CLI as real processes on a
# loopback Cyclone DDS domain of their own per test (harness.h).
add_library(servotune_integration_harness STATIC harness.cc)
target_compile_options(servotune_integration_harness PRIVATE ${SERVOTUNE_WARNINGS})
target_compile_definitions(servotune_integration_harness PRIVATE
  SERVOTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
  SERVOTUNE_PLUGIN_DIR="${SERVOTUNE_PLUGIN_DIR}")

servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/bus_integration_test.cc
  servotune_integration_harness servotune_bus servotune_server_core)
target_include_directories(bus_integration_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The processes under test.
set(SERVOTUNE_INTEGRATION_DEPS servotuned servotune-worker servotune
  servotune_plugin_test_sleep servotune_plugin_test_crash servotune_plugin_test_noop)
if(TARGET servotune_plugin_analysis)
  list(APPEND SERVOTUNE_INTEGRATION_DEPS servotune_plugin_analysis)
endif()
add_dependencies(bus_integration_test ${SERVOTUNE_INTEGRATION_DEPS})

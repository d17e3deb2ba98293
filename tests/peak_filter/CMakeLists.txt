# The scan-stage fixture (clients/sim/make_scan_stage.py, Debian's python with numpy) is generated
# into the build tree: four ~1.7 MB requests, too large to commit. The fourth is the balanced
# variant of the x request (E_u scaled to where the circle and the Gershgorin bounds meet; the scale
# is found by find_balanced_coupling.py, offline).
set(PEAK_FILTER_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
set(PEAK_FILTER_REQUESTS
  ${PEAK_FILTER_DATA}/peak_filter_request.json
  ${PEAK_FILTER_DATA}/peak_filter_request_all_axes.json
  ${PEAK_FILTER_DATA}/peak_filter_request_infeasible.json
  ${PEAK_FILTER_DATA}/peak_filter_request_balanced.json)
add_custom_command(OUTPUT ${PEAK_FILTER_REQUESTS}
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/clients/sim/make_scan_stage.py ${PEAK_FILTER_DATA}
  DEPENDS ${PROJECT_SOURCE_DIR}/clients/sim/make_scan_stage.py
  COMMENT "peak_filter fixture: the 6-DOF scan stage requests")
add_custom_target(peak_filter_fixture DEPENDS ${PEAK_FILTER_REQUESTS})

# The method on the fixture, checked independently; the CLI's exit code 3.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/peak_filter_test.cc servotune_peak_filter_method)
target_compile_definitions(peak_filter_test PRIVATE PEAK_FILTER_DATA="${PEAK_FILTER_DATA}")
add_dependencies(peak_filter_test peak_filter_fixture servotune servotune_plugin_peak_filter)

# --server: servotuned and the CLI as real processes over DDS (tests/integration/harness.h).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/peak_filter_server_test.cc
  servotune_integration_harness servotune_bus)
target_include_directories(peak_filter_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(peak_filter_server_test PRIVATE PEAK_FILTER_DATA="${PEAK_FILTER_DATA}")
add_dependencies(peak_filter_server_test peak_filter_fixture servotuned servotune-worker servotune
  servotune_plugin_peak_filter)

if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(peak_filter_bench peak_filter_bench.cc)
  target_compile_options(peak_filter_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(peak_filter_bench PRIVATE servotune_peak_filter_method benchmark::benchmark)
  target_compile_definitions(peak_filter_bench PRIVATE PEAK_FILTER_DATA="${PEAK_FILTER_DATA}")
  add_dependencies(peak_filter_bench peak_filter_fixture)
endif()

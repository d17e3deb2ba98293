# The multirate_ff plugin (issue 19): M Table 2.1 and the two-inertia bench against the scipy
# reference (multirate_ff_reference.py), bad input, and the same designs through servotuned.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/table21_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/two_inertia_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/evaluation_test.cc servotune_multirate_ff_method)
# The machine runs of servotune-sim multirate-ff against the plugin's own evaluation.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/machine_test.cc servotune_multirate_ff_method servotune_sim)

# Through servotuned over DDS (real processes, tests/integration/harness.h).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/multirate_ff_server_test.cc servotune_integration_harness servotune_bus)
target_include_directories(multirate_ff_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(multirate_ff_server_test servotuned servotune-worker servotune servotune-sim servotune_plugin_multirate_ff)

if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(multirate_ff_bench ${CMAKE_CURRENT_SOURCE_DIR}/multirate_ff_bench.cc)
  target_compile_options(multirate_ff_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(multirate_ff_bench PRIVATE servotune_multirate_ff_method benchmark::benchmark)
  target_compile_definitions(multirate_ff_bench PRIVATE SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The ilc plugin (issue 8): differentiators, the update against independent dense formulas, the
# simulated machine (single mass, suspended beam, Table 4.1), and the same trials through servotuned.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/differentiator_test.cc servotune_ilc_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/ilc_update_test.cc servotune_ilc_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/simulated_machine_test.cc servotune_ilc_method servotune_sim)

# The same trials through servotuned over DDS (real processes, tests/integration/harness.h).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/ilc_server_test.cc servotune_integration_harness servotune_bus)
target_include_directories(ilc_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(ilc_server_test servotuned servotune-worker servotune servotune-sim servotune_plugin_ilc)

if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(ilc_bench ${CMAKE_CURRENT_SOURCE_DIR}/ilc_bench.cc)
  target_compile_options(ilc_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(ilc_bench PRIVATE servotune_ilc_method benchmark::benchmark)
endif()

# The resonant_filter plugin: the method on the HDD benchmark (library level), the CLI, and the
# server path over DDS.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/resonant_filter_test.cc servotune_resonant_filter_method)
add_dependencies(resonant_filter_test servotune servotune_plugin_resonant_filter make_hdd_request)

# Through servotuned over DDS (real processes, a domain of its own).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/resonant_filter_server_test.cc
  servotune_integration_harness)
target_include_directories(resonant_filter_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(resonant_filter_server_test servotune servotuned servotune-worker
  servotune_plugin_resonant_filter make_hdd_request)

if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(resonant_filter_bench resonant_filter_bench.cc)
  target_compile_options(resonant_filter_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(resonant_filter_bench PRIVATE servotune_resonant_filter_method
    benchmark::benchmark)
endif()

# The mode_shape plugin: the method and the CLI (mode_shape_test), the --server path through a real
# servotuned on DDS (mode_shape_server_test), and the benchmark (not run by ctest).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/mode_shape_test.cc servotune_mode_shape_method)
add_dependencies(mode_shape_test servotune servotune_plugin_mode_shape)

servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/mode_shape_server_test.cc servotune_mode_shape_method
  servotune_integration_harness servotune_bus)  # servotune_bus: bus::DesignClient
target_include_directories(mode_shape_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(mode_shape_server_test servotune servotuned servotune-worker
  servotune_plugin_mode_shape)

if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(mode_shape_bench mode_shape_bench.cc)
  target_compile_options(mode_shape_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(mode_shape_bench PRIVATE servotune_mode_shape_method benchmark::benchmark)
  target_compile_definitions(mode_shape_bench PRIVATE SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

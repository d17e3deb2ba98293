# The loop_shaping plugin (issue 18): the method against Octave's ncfsyn and the paper's claims, the
# CLI and bad input (loop_shaping_test), the --server path through a real servotuned
# (loop_shaping_server_test), and the benchmark against Octave (not run by ctest).
add_library(servotune_loop_shaping_octave STATIC octave_reference.cc)
target_compile_options(servotune_loop_shaping_octave PRIVATE ${SERVOTUNE_WARNINGS})
target_compile_definitions(servotune_loop_shaping_octave PRIVATE
  SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(servotune_loop_shaping_octave PUBLIC servotune_sdk)
target_include_directories(servotune_loop_shaping_octave PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/loop_shaping_test.cc servotune_loop_shaping_method
  servotune_loop_shaping_octave)
add_dependencies(loop_shaping_test servotune servotune_plugin_loop_shaping)

# The same request through servotuned over DDS (real processes, tests/integration/harness.h).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/loop_shaping_server_test.cc
  servotune_integration_harness servotune_bus)  # servotune_bus: bus::DesignClient
target_include_directories(loop_shaping_server_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(loop_shaping_server_test servotune servotuned servotune-worker
  servotune_plugin_loop_shaping)

if(SERVOTUNE_BENCH)
  add_executable(loop_shaping_bench ${CMAKE_CURRENT_SOURCE_DIR}/loop_shaping_bench.cc)
  target_compile_options(loop_shaping_bench PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(loop_shaping_bench PRIVATE servotune_loop_shaping_method
    servotune_loop_shaping_octave)
  target_compile_definitions(loop_shaping_bench PRIVATE SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

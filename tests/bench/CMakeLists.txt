# Every tests/bench/*_bench.cc is one Google Benchmark executable (not run by ctest).
if(SERVOTUNE_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
  foreach(src ${bench_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${SERVOTUNE_WARNINGS})
    target_link_libraries(${name} PRIVATE servotune_sdk benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE
      SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      SERVOTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
      SERVOTUNE_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_PATH}"
    SERVOTUNE_TEST_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_DIR}")
  endforeach()
endif()

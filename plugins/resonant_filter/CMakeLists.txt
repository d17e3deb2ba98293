# The resonant-filter method (DESIGN.md §3.2) as a library (tests, benchmark, the request generator)
# and as a plugin: request.cc (reading and validation, defaults.h), resonant_design.cc and
# resonant_filter.cc (the method), explanation.cc, result.cc (the result, report and outcome).
add_library(servotune_resonant_filter_method STATIC
  request.cc resonant_design.cc resonant_filter.cc explanation.cc result.cc hdd_benchmark.cc)
target_include_directories(servotune_resonant_filter_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_resonant_filter_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_resonant_filter_method PUBLIC servotune_sdk)

servotune_plugin(resonant_filter SOURCES plugin.cc LIBS servotune_resonant_filter_method)

# make_hdd_request: the benchmark data (shared/data/hdd_benchmark) as a request JSON.
add_executable(make_hdd_request make_hdd_request.cc)
target_compile_options(make_hdd_request PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(make_hdd_request PRIVATE servotune_resonant_filter_method)
set_target_properties(make_hdd_request PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

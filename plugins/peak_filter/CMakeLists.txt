# The peak-filter method (DESIGN.md §3.1, M ch. 7) as a library (tests, benchmarks) and as a plugin:
# request.cc (reading and validation, defaults.h), axis_design.cc and peak_filter.cc (the method),
# explanation.cc (what fails, what to relax), result.cc (the result, report and outcome).
add_library(servotune_peak_filter_method STATIC
  request.cc axis_design.cc peak_filter.cc explanation.cc result.cc)
target_include_directories(servotune_peak_filter_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_peak_filter_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_peak_filter_method PUBLIC servotune_sdk)

servotune_plugin(peak_filter SOURCES plugin.cc LIBS servotune_peak_filter_method)

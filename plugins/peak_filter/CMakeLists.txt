# The peak-filter method (DESIGN.md §3.1, M ch. 7) as a library (tests, benchmarks) and as a plugin.
add_library(servotune_peak_filter_method STATIC axis_design.cc peak_filter.cc)
target_include_directories(servotune_peak_filter_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_peak_filter_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_peak_filter_method PUBLIC servotune_sdk)

servotune_plugin(peak_filter SOURCES plugin.cc LIBS servotune_peak_filter_method)

# The mode_shape method (DESIGN.md §3.3) as a library (tests, benchmarks) and as a plugin.
add_library(servotune_mode_shape_method STATIC mode_shape.cc)
target_include_directories(servotune_mode_shape_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_mode_shape_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_mode_shape_method PUBLIC servotune_sdk)

servotune_plugin(mode_shape SOURCES plugin.cc LIBS servotune_mode_shape_method)

# The mode_shape method (DESIGN.md §3.3) as a library (tests, benchmarks) and as a plugin:
# request.cc (reading and validation, defaults.h), mode_shape.cc (the mode shapes), notches.cc
# (the notch tuning), design.cc (the whole design), explanation.cc, result.cc (the result, report
# and outcome).
add_library(servotune_mode_shape_method STATIC
  request.cc mode_shape.cc notches.cc design.cc explanation.cc result.cc)
target_include_directories(servotune_mode_shape_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_mode_shape_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_mode_shape_method PUBLIC servotune_sdk)

servotune_plugin(mode_shape SOURCES plugin.cc LIBS servotune_mode_shape_method)

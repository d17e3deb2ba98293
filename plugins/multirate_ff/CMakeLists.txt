# The multirate_ff method as a library (tests, benchmarks, servotune-sim) and as a plugin.
add_library(servotune_multirate_ff_method STATIC
  model.cc
  reference.cc
  zeros.cc
  single_rate.cc
  multirate_law.cc
  multiplicative.cc
  approach.cc
  evaluation.cc
  result.cc
  multirate_ff.cc)
target_include_directories(servotune_multirate_ff_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_multirate_ff_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_multirate_ff_method PUBLIC servotune_sdk)

servotune_plugin(multirate_ff SOURCES plugin.cc LIBS servotune_multirate_ff_method)

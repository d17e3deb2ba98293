# The loop_shaping method (DESIGN.md §3.6, Boeren et al.) as a library (tests, benchmarks) and as a
# plugin.
add_library(servotune_loop_shaping_method STATIC
  modal_plant.cc
  directionality.cc
  weights.cc
  ncf_synthesis.cc
  closed_loop.cc
  request.cc
  design.cc
  result.cc
  report.cc
  loop_shaping.cc)
target_include_directories(servotune_loop_shaping_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_loop_shaping_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_loop_shaping_method PUBLIC servotune_sdk)

servotune_plugin(loop_shaping SOURCES plugin.cc LIBS servotune_loop_shaping_method)

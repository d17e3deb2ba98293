# The ilc method as a library (tests, benchmarks, the simulator's checks) and as a plugin.
add_library(servotune_ilc_method STATIC
  differentiator.cc
  process_sensitivity.cc
  basis_update.cc
  lifted_update.cc
  ilc.cc)
target_include_directories(servotune_ilc_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_ilc_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_ilc_method PUBLIC servotune_sdk)

servotune_plugin(ilc SOURCES plugin.cc LIBS servotune_ilc_method)

# The ilc method as a library (tests, benchmarks, the simulator's checks) and as a plugin:
# request.cc (reading and validation, defaults.h), the differentiators, the process sensitivity,
# the two updates, and ilc.cc (one update with its result, report and outcome).
add_library(servotune_ilc_method STATIC
  request.cc
  differentiator.cc
  process_sensitivity.cc
  basis_update.cc
  lifted_update.cc
  ilc.cc)
target_include_directories(servotune_ilc_method PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_ilc_method PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_ilc_method PUBLIC servotune_sdk)

servotune_plugin(ilc SOURCES plugin.cc LIBS servotune_ilc_method)

# servotune-sim: the simulated machine (a library for the tests, and the executable).
add_library(servotune_sim STATIC simulated_machine.cc ilc_trials.cc multirate_ff_trials.cc)
target_include_directories(servotune_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_sim PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_sim PUBLIC servotune_sdk)

add_executable(servotune-sim main.cc multirate_ff_command.cc plugin_call.cc)
target_compile_options(servotune-sim PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune-sim PRIVATE servotune_sim servotune_command_line servotune_bus)
set_target_properties(servotune-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Argument parsing and exit codes, shared with the other client programs (clients/sim).
add_library(servotune_command_line STATIC command_line.cc)
target_include_directories(servotune_command_line PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_command_line PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_command_line PUBLIC servotune_core)

file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/command_line.cc)
add_executable(servotune ${CLI_SOURCES})
target_compile_options(servotune PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune PRIVATE servotune_command_line servotune_sdk servotune_bus
  servotune_formats servotune_report)
set_target_properties(servotune PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

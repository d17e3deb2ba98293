# server/bus: the DDS side shared by servotuned, the CLI and the simulator (DESIGN.md §1). No control
# maths and no plugin code: it links the core, Cyclone DDS and the idlc-generated topic types, and
# nothing of the numerical sdk (servotune_check_layering below makes that a configure error, and
# the ctest layering_symbols checks the built library).
#
# servotune_bus_messages: the topics as plain C++ values and the request states, without DDS, for
# the code that must not know DDS exists (the dispatcher, the job store).
add_library(servotune_bus_messages STATIC
  src/design_state.cc
  src/messages.cc)
target_include_directories(servotune_bus_messages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(servotune_bus_messages PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_bus_messages PUBLIC servotune_core)

# servotune_bus: topics, QoS, RAII entities, the participant and the design client.
add_library(servotune_bus STATIC
  src/dds_status.cc
  src/topics.cc
  src/participant.cc
  src/design_client.cc)
target_compile_options(servotune_bus PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_bus PUBLIC servotune_bus_messages servotune_idl CycloneDDS::ddsc)
target_compile_definitions(servotune_bus PRIVATE
  SERVOTUNE_DDS_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

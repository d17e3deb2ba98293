# servotune_bus: the DDS side shared by servotuned and the CLI (topics, QoS, RAII entities, the design
# client). No control maths and no plugin code: it links the SDK for Status only.
add_library(servotune_bus STATIC
  dds_status.cc
  messages.cc
  topics.cc
  participant.cc
  design_client.cc)
target_include_directories(servotune_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(servotune_bus PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_bus PUBLIC servotune_idl CycloneDDS::ddsc servotune_sdk)
target_compile_definitions(servotune_bus PRIVATE
  SERVOTUNE_DDS_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

# Protobuf payloads: every .proto under proto/ goes into one SHARED library: plugins, CLI and server
# must share one copy of the generated descriptors (two copies abort at load), and the CLI resolves any
# payload_type by name through the generated descriptor pool.
file(GLOB_RECURSE SERVOTUNE_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/*.proto)
add_library(servotune_proto SHARED ${SERVOTUNE_PROTOS})
protobuf_generate(TARGET servotune_proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/proto
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/proto)
target_include_directories(servotune_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/proto)
target_link_libraries(servotune_proto PUBLIC protobuf::libprotobuf)

# Bus topics (DESIGN.md §5) compiled by idlc, when idl/servotune.idl exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl)
  idlc_generate(TARGET servotune_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl WARNINGS no-implicit-extensibility)
endif()

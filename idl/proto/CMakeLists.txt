# Protobuf payloads: every .proto under here goes into one SHARED library: plugins, CLI and server
# must share one copy of the generated descriptors (two copies abort at load), and the CLI resolves any
# payload_type by name through the generated descriptor pool.
# Generated from this folder so protoc names the files as they import each other
# ("servotune/v1/common.proto") and the headers land at <binary dir>/servotune/v1/*.pb.h.
file(GLOB_RECURSE SERVOTUNE_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(servotune_proto SHARED ${SERVOTUNE_PROTOS})
protobuf_generate(TARGET servotune_proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(servotune_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(servotune_proto PUBLIC protobuf::libprotobuf)

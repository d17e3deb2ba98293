# Protobuf payloads (servotune_proto): see proto/CMakeLists.txt.
add_subdirectory(proto)

# Bus topics (DESIGN.md §5) compiled by idlc, when idl/servotune.idl exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl)
  idlc_generate(TARGET servotune_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl WARNINGS no-implicit-extensibility)
endif()

# Protobuf payloads (servotune_proto): see proto/CMakeLists.txt.
add_subdirectory(proto)

# Bus topics (DESIGN.md §5) compiled by idlc, when idl/servotune.idl exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl)
  # idlc_generate makes an INTERFACE target whose generated .c compiles into every consumer; wrap it in
  # one static library so the topic descriptors exist once however many targets use the bus.
  idlc_generate(TARGET servotune_idl_sources FILES ${CMAKE_CURRENT_SOURCE_DIR}/servotune.idl WARNINGS no-implicit-extensibility)
  add_library(servotune_idl STATIC)
  target_link_libraries(servotune_idl PRIVATE servotune_idl_sources PUBLIC CycloneDDS::ddsc)
  target_include_directories(servotune_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
endif()

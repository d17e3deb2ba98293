# libservotune_core (DESIGN.md §1): status and its macros, clocks, text formatting, protobuf JSON,
# whole-file text I/O, the heap policy and the structured log. The one library that everything
# links: the sdk, the plugin host, the bus, the server and the worker. No numerics: it links
# protobuf (for JSON) and nothing else. Its headers keep the servotune/sdk/ prefix they had when
# they were part of the sdk, so plugin sources did not change.
add_library(servotune_core STATIC
  src/json.cc
  src/log.cc
  src/memory.cc
  src/status.cc
  src/text_file.cc)
target_include_directories(servotune_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(servotune_core PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_core PUBLIC protobuf::libprotobuf Threads::Threads)

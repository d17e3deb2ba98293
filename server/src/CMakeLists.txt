# ---- server core (job store, worker pool, worker protocol) and servotune-worker -------------------
# The server process never runs plugin or control code: the core links the SDK only for Status
# (the static library contributes just the objects used) and includes only status.h and the plugin
# headers. servotune-worker is the process that dlopens the plugins (DESIGN.md §6).
add_library(servotune_server_core STATIC
  job_store.cc
  worker_pool.cc
  worker_protocol.cc)
target_include_directories(servotune_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_server_core PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_server_core PUBLIC servotune_sdk SQLite::SQLite3 Threads::Threads)

# log.cc (the server's JSON log lines) is compiled in directly: the worker needs nothing else of the
# daemon, and must not link the bus.
add_executable(servotune-worker ${PROJECT_SOURCE_DIR}/server/worker/main.cc log.cc)
target_compile_options(servotune-worker PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune-worker PRIVATE servotune_server_core servotune_sdk)
set_target_properties(servotune-worker PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# ---- end of server core ---------------------------------------------------------------------------

# ---- bus, dispatcher and servotuned (the bus side, DESIGN.md §5-6) --------------------------------
add_subdirectory(bus)

# The daemon's parts (config, logs, dispatcher, bus adapter) as a library, so tests link them too.
add_library(servotune_daemon STATIC
  config.cc
  log.cc
  dispatcher.cc
  bus_adapter.cc)
target_include_directories(servotune_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_daemon PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_daemon PUBLIC servotune_server_core servotune_bus servotune_proto)

add_executable(servotuned main.cc)
target_compile_options(servotuned PRIVATE ${SERVOTUNE_WARNINGS})
target_compile_definitions(servotuned PRIVATE SERVOTUNE_VERSION="${PROJECT_VERSION}")
target_link_libraries(servotuned PRIVATE servotune_daemon)
set_target_properties(servotuned PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# ---- end of bus side ------------------------------------------------------------------------------

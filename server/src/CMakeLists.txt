# ---- server core (job store, worker pool, worker protocol) and servotune-worker -------------------
# The server process never runs plugin or control code: the core links the SDK only for Status
# (the static library contributes just the objects used) and includes only status.h and the plugin
# headers. servotune-worker is the process that dlopens the plugins (DESIGN.md §6).
add_library(servotune_server_core STATIC
  job_store.cc)
target_include_directories(servotune_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_server_core PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_server_core PUBLIC servotune_sdk SQLite::SQLite3 Threads::Threads)
# ---- end of server core ---------------------------------------------------------------------------

# ---- bus, dispatcher and servotuned (the bus side, DESIGN.md §5-6) --------------------------------
add_subdirectory(bus)
# ---- end of bus side ------------------------------------------------------------------------------

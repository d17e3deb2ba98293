# servotuned and servotune-worker (DESIGN.md §6). The server knows no control maths: nothing here
# links the numerical sdk (servotune_check_layering in the top-level CMakeLists.txt makes that a
# configure error, and the ctest layering_symbols checks the built binaries). The worker runs
# plugin code, but through the plugin host only; each plugin library brings its own numerics.

# The pipe protocol between the worker pool and servotune-worker.
add_library(servotune_worker_protocol STATIC worker_protocol.cc)
target_include_directories(servotune_worker_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_worker_protocol PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_worker_protocol PUBLIC servotune_core)

add_executable(servotune-worker ${PROJECT_SOURCE_DIR}/server/worker/main.cc)
target_compile_options(servotune-worker PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune-worker PRIVATE servotune_worker_protocol servotune_plugin_host)
set_target_properties(servotune-worker PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The worker pool: worker processes (RAII), one request's run on a worker, the pool's slots.
add_library(servotune_worker_pool STATIC
  worker_process.cc
  worker_run.cc
  worker_pool.cc)
target_compile_options(servotune_worker_pool PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_worker_pool PUBLIC servotune_worker_protocol Threads::Threads)

# The job store: the interface (job_store.h) and its SQLite backend.
add_library(servotune_job_store STATIC sqlite_job_store.cc)
target_include_directories(servotune_job_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_job_store PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_job_store PUBLIC servotune_core servotune_bus_messages
  SQLite::SQLite3)

# The daemon's parts (configuration, the dispatcher and its units, the bus adapter) as a library,
# so tests link them too.
add_library(servotune_daemon STATIC
  config.cc
  envelope.cc
  job_queue.cc
  publication.cc
  heartbeat.cc
  dispatcher.cc
  bus_adapter.cc)
target_compile_options(servotune_daemon PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_daemon PUBLIC servotune_job_store servotune_worker_pool
  servotune_bus servotune_proto servotune_plugin_host)

add_executable(servotuned main.cc)
target_compile_options(servotuned PRIVATE ${SERVOTUNE_WARNINGS})
target_compile_definitions(servotuned PRIVATE SERVOTUNE_VERSION="${PROJECT_VERSION}")
target_link_libraries(servotuned PRIVATE servotune_daemon)
set_target_properties(servotuned PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

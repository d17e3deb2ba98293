# Fault tests of the server core: crashing, hanging and cancelled plugins in supervised workers.

# The globs in tests/CMakeLists.txt and tests/bench make job_store_test, worker_pool_bench and
# job_store_bench but link only the SDK; they also need the job store or the worker pool.
# tests/bench is added after this folder, so the link is deferred to the end of tests/.
function(servotune_link_server_tests)
  if(TARGET job_store_test)
    target_link_libraries(job_store_test PRIVATE servotune_job_store)
  endif()
  if(TARGET worker_pool_bench)
    target_link_libraries(worker_pool_bench PRIVATE servotune_worker_pool)
    add_dependencies(worker_pool_bench servotune-worker servotune_plugin_test_noop)
  endif()
  if(TARGET job_store_bench)
    target_link_libraries(job_store_bench PRIVATE servotune_job_store)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR}/tests CALL servotune_link_server_tests)

# The pool runs the real servotune-worker over the real test plugins (tests/plugins).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/worker_pool_test.cc servotune_worker_pool)
target_compile_definitions(worker_pool_test PRIVATE
  SERVOTUNE_REFUSED_PLUGIN_DIR="${SERVOTUNE_REFUSED_PLUGIN_DIR}")
add_dependencies(worker_pool_test servotune-worker servotune_plugin_test_sleep
  servotune_plugin_test_crash servotune_plugin_test_noop servotune_plugin_test_wrong_api)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/worker_protocol_test.cc servotune_worker_protocol)
# The cancel/deadline state machine and the frame reading of one run, apart (no processes).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/worker_run_test.cc servotune_worker_pool)

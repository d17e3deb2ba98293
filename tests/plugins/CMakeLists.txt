# Test-only plugins for the server's fault and integration tests, in a directory of their own
# (SERVOTUNE_TEST_PLUGIN_DIR): the tests run servers on the plugin path SERVOTUNE_TEST_PLUGIN_PATH.
servotune_plugin(test_sleep SOURCES test_sleep.cc OUTPUT_DIR ${SERVOTUNE_TEST_PLUGIN_DIR})
servotune_plugin(test_crash SOURCES test_crash.cc OUTPUT_DIR ${SERVOTUNE_TEST_PLUGIN_DIR})
servotune_plugin(test_noop SOURCES test_noop.cc OUTPUT_DIR ${SERVOTUNE_TEST_PLUGIN_DIR})

# A library built as if for plugin API version 999: the loader must refuse it. Kept out of the
# plugin directory (it would be refused, with a log line, by every server start); the fault test
# copies it into a directory of its own.
servotune_plugin(test_wrong_api SOURCES test_wrong_api.cc)
set(SERVOTUNE_REFUSED_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/refused CACHE INTERNAL "")
set_target_properties(servotune_plugin_test_wrong_api PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${SERVOTUNE_REFUSED_PLUGIN_DIR})

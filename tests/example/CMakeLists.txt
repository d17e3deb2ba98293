# The example plugin (plugins/example) through the CLI, as a newcomer's copy would be tested.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/example_test.cc)
add_dependencies(example_test servotune servotune_plugin_example)

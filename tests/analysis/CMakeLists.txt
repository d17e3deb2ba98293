servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/analysis_test.cc servotune_analysis)
# The test runs the CLI and loads the plugin: both must be built first.
add_dependencies(analysis_test servotune servotune_plugin_analysis)

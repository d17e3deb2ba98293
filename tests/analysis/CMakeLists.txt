servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/analysis_test.cc servotune_analysis)
# The test runs the CLI and loads the plugin: both must be built first.
add_dependencies(analysis_test servotune servotune_plugin_analysis)
# Against Octave's control package (octave-cli, deploy/install-deps.sh), and through the CLI.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/analysis_margins_test.cc servotune_analysis)
add_dependencies(analysis_margins_test servotune servotune_plugin_analysis)

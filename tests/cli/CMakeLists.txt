# The clients' verdicts and reports (issue 13): every bundled example through the CLI and
# servotune-sim against what main printed before the results moved into DesignOutcome
# (fixtures/, capture_fixtures.sh), and the verdict of an outcome through the test_noop echo.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/cli_examples_test.cc)
target_compile_definitions(cli_examples_test PRIVATE
  PEAK_FILTER_DATA="${PROJECT_BINARY_DIR}/tests/peak_filter/data")
add_dependencies(cli_examples_test servotune servotune-sim peak_filter_fixture
  servotune_plugin_analysis servotune_plugin_peak_filter servotune_plugin_mode_shape
  servotune_plugin_resonant_filter servotune_plugin_ilc servotune_plugin_loop_shaping
  servotune_plugin_multirate_ff servotune_plugin_test_noop)

# clients/report (issue 17): the figures' numbers against the plugins' own (report_test), and the
# pages in headless Chromium (browser_test.js with playwright-core from the report's npm lock and
# Debian's chromium; one CTest per bundled example, each a few seconds).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/report_test.cc servotune_report)
target_include_directories(report_test PRIVATE ${PROJECT_SOURCE_DIR}/clients/report)
add_dependencies(report_test servotune-sim servotune_plugin_peak_filter
  servotune_plugin_resonant_filter servotune_plugin_mode_shape servotune_plugin_analysis
  servotune_plugin_ilc)

find_program(NODE_EXECUTABLE node)
if(NOT NODE_EXECUTABLE)
  message(WARNING "node not found: the report browser tests are not built (deploy/install-deps.sh)")
  return()
endif()
foreach(case analysis peak_filter peak_filter_without_request resonant_filter mode_shape ilc_run
        fleet png)
  add_test(NAME report_browser_${case}
    COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.js --case ${case}
            --bin ${CMAKE_BINARY_DIR}/bin --examples ${PROJECT_SOURCE_DIR}/deploy/examples
            --work ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(report_browser_${case} PROPERTIES TIMEOUT 180
    ENVIRONMENT "NODE_PATH=${SERVOTUNE_REPORT_NODE_MODULES}")
endforeach()

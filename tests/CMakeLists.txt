# Every tests/unit/*_test.cc (and tests/<plugin>/*_test.cc) is one GoogleTest executable.
function(servotune_test src)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${SERVOTUNE_WARNINGS})
  target_link_libraries(${name} PRIVATE servotune_sdk GTest::gtest GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE
    SERVOTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SERVOTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SERVOTUNE_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_PATH}"
    SERVOTUNE_TEST_PLUGIN_DIR="${SERVOTUNE_TEST_PLUGIN_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cc)
foreach(t ${unit_tests})
  servotune_test(${t})
endforeach()

add_subdirectory(plugins)  # test-only plugins for the server's fault and integration tests
# Every other tests/<folder> with a CMakeLists.txt (one per plugin, plus integration, fault, bench).
file(GLOB test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  if(NOT dir STREQUAL "plugins" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The layers hold in the built files too (DESIGN.md §1, issue 13): servotuned, servotune-worker and
# the bus libraries contain no Eigen, CHOLMOD/SuiteSparse or Ipopt symbol and need no such shared
# library. The configure step checks the link graph (cmake/layering.cmake); this checks what the
# linker made of it. The second test is the check of the check: the sdk, which does hold those
# symbols, must be seen to hold them.
add_test(NAME layering_symbols
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_no_numerics.sh
    $<TARGET_FILE:servotuned> $<TARGET_FILE:servotune-worker>
    $<TARGET_FILE:servotune_bus> $<TARGET_FILE:servotune_bus_messages>)
add_test(NAME layering_symbols_sees_the_sdk
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_no_numerics.sh --expect-found
    $<TARGET_FILE:servotune_sdk>)

# The multirate_ff plugin (issue 19): M Table 2.1 and the two-inertia bench against the scipy
# reference (multirate_ff_reference.py), bad input, and the same designs through servotuned.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/table21_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/two_inertia_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.cc servotune_multirate_ff_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/evaluation_test.cc servotune_multirate_ff_method)

# The ilc plugin (issue 8): differentiators, the update against independent dense formulas, the
# simulated machine (single mass, suspended beam, Table 4.1), and the same trials through servotuned.
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/differentiator_test.cc servotune_ilc_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/ilc_update_test.cc servotune_ilc_method)
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/simulated_machine_test.cc servotune_ilc_method servotune_sim)

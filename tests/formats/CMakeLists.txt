# Measurement file formats (issue 17): UFF58 / 58b and MATLAB .mat files made independently of the
# readers (make_uff58.py from the format specification; make_mat.py with scipy.io.savemat for v5
# and h5py in MATLAB's HDF5 layout for v7.3), generated into the build tree.
set(FORMATS_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
add_custom_command(OUTPUT ${FORMATS_DATA}/uff.stamp
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_uff58.py ${FORMATS_DATA}/uff
  COMMAND ${CMAKE_COMMAND} -E touch ${FORMATS_DATA}/uff.stamp
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_uff58.py
  COMMENT "formats fixture: UFF58 files from the specification")
add_custom_target(formats_fixture DEPENDS ${FORMATS_DATA}/uff.stamp)

servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/uff58_test.cc)
target_include_directories(uff58_test PRIVATE ${PROJECT_SOURCE_DIR}/plugins/sdk/src)
target_compile_definitions(uff58_test PRIVATE FORMATS_DATA="${FORMATS_DATA}")
add_dependencies(uff58_test formats_fixture)

add_custom_command(OUTPUT ${FORMATS_DATA}/mat.stamp
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_mat.py ${FORMATS_DATA}/mat
  COMMAND ${CMAKE_COMMAND} -E touch ${FORMATS_DATA}/mat.stamp
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_mat.py
  COMMENT "formats fixture: .mat files by scipy (v5) and h5py (v7.3)")
add_custom_target(formats_mat_fixture DEPENDS ${FORMATS_DATA}/mat.stamp)

foreach(t mat_frf_test frf_file_test)
  servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/${t}.cc servotune_formats)
  target_compile_definitions(${t} PRIVATE FORMATS_DATA="${FORMATS_DATA}"
    FORMATS_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(${t} formats_fixture formats_mat_fixture)
endforeach()

# The CLI with these files (convert, analyze with UFF/MAT inputs, design with a binary request).
servotune_test(${CMAKE_CURRENT_SOURCE_DIR}/convert_cli_test.cc)
target_compile_definitions(convert_cli_test PRIVATE FORMATS_DATA="${FORMATS_DATA}")
add_dependencies(convert_cli_test formats_fixture formats_mat_fixture servotune
  servotune_plugin_analysis)

# libservotune_formats: measurement files (MATLAB .mat through libmatio, and the one FRF file
# reader/writer that picks the format) and protobuf message files, for the client programs. Kept
# apart from the sdk so plugins and the server do not link libmatio and HDF5.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
file(GLOB FORMATS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servotune_formats STATIC ${FORMATS_SOURCES})
target_include_directories(servotune_formats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(servotune_formats PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_formats PUBLIC servotune_sdk PRIVATE PkgConfig::MATIO)

# libservotune_sdk: everything two plugins share (DESIGN.md §1). One source folder per module.
# Below it: the core (core/: status, text, json, log), which everything links, and the plugin host
# (host/: the plugin ABI and the loader), which the worker and the CLI link without the numerics.
add_subdirectory(core)
add_subdirectory(host)

file(GLOB_RECURSE SDK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(servotune_sdk STATIC ${SDK_SOURCES})
target_include_directories(servotune_sdk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(servotune_sdk PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_sdk PUBLIC servotune_core servotune_plugin_host servotune_proto
  Eigen3::Eigen servotune_cholmod Threads::Threads)
if(SERVOTUNE_WITH_IPOPT)
  target_link_libraries(servotune_sdk PUBLIC PkgConfig::IPOPT)
  target_compile_definitions(servotune_sdk PUBLIC SERVOTUNE_WITH_IPOPT=1)
endif()
# LAPACK from Debian (liblapack-dev, liblapacke-dev): the ordered real Schur form (dgees) and
# Sylvester solver (dtrsyl) of the riccati module.
find_package(LAPACK REQUIRED)
find_library(LAPACKE_LIBRARY lapacke REQUIRED)
target_link_libraries(servotune_sdk PUBLIC ${LAPACKE_LIBRARY} LAPACK::LAPACK)

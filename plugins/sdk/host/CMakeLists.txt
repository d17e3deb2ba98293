# libservotune_plugin_host: the host side of the plugin ABI (servotune/plugin.h): dlopen a plugin
# library, check its API version, run it. No numerics: it links the core only, so the worker
# process (servotune-worker) that runs plugins for the server links neither Eigen nor CHOLMOD nor
# Ipopt itself; each plugin library brings its own. Used by the worker and the CLI's --local mode;
# servotuned uses only its plugin directory default and the ABI version.
add_library(servotune_plugin_host STATIC
  src/plugin_loader.cc
  src/plugin_directory.cc)
target_include_directories(servotune_plugin_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(servotune_plugin_host PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_plugin_host PUBLIC servotune_core ${CMAKE_DL_LIBS})
target_compile_definitions(servotune_plugin_host PRIVATE
  SERVOTUNE_DEFAULT_PLUGIN_DIR="${SERVOTUNE_PLUGIN_DIR}")

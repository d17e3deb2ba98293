# The analysis method as a library (for tests and the CLI's library-level checks) and as a plugin:
# analysis.cc (the request with its defaults.h, the method, the outcome), report.cc (its report).
add_library(servotune_analysis STATIC analysis.cc report.cc)
target_include_directories(servotune_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(servotune_analysis PRIVATE ${SERVOTUNE_WARNINGS})
target_link_libraries(servotune_analysis PUBLIC servotune_sdk)

servotune_plugin(analysis SOURCES plugin.cc LIBS servotune_analysis)

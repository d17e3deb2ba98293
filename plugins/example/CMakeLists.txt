# The example plugin: copy this folder to plugins/<name>/ to start a plugin (README, "The design
# plugins"); the folder's CMakeLists.txt is all the build needs to find it.
servotune_plugin(example SOURCES example.cc)

# servotuned (DESIGN.md §5-6). Built once its sources exist.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/CMakeLists.txt)
  add_subdirectory(src)
endif()

pernav_add_test(demos_test
  SOURCES demos_format_test.cpp demos_spline_test.cpp demos_drive_test.cpp demos_data_test.cpp
  LIBS pernav::demos pernav::world2d pernav::common)
# The pictures go to the build tree, wherever the binary is run from.
target_compile_definitions(demos_test PRIVATE PERNAV_DEMOS_SVG_DIR="${CMAKE_CURRENT_BINARY_DIR}/demos_svg")

# The authoring preview (not a test): drives files and draws them.
add_executable(demos_preview demos_preview.cpp)
target_link_libraries(demos_preview PRIVATE pernav::demos)
target_compile_definitions(demos_preview PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

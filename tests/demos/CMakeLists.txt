pernav_add_test(demos_test
  SOURCES demos_format_test.cpp demos_spline_test.cpp demos_drive_test.cpp demos_data_test.cpp
  LIBS pernav::demos pernav::world2d pernav::common)

# The authoring preview (not a test): drives files and draws them.
add_executable(demos_preview demos_preview.cpp)
target_link_libraries(demos_preview PRIVATE pernav::demos)
target_compile_definitions(demos_preview PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

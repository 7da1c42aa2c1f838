pernav_add_test(personas_tests
  SOURCES personas_test.cpp
  LIBS pernav::personas pernav::demos pernav::metrics pernav::world2d pernav::common)
add_executable(personas_measure personas_measure.cpp)
target_link_libraries(personas_measure PRIVATE pernav::personas)
target_compile_definitions(personas_measure PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(personas_tests PRIVATE tomlplusplus::tomlplusplus)
add_executable(personas_bound personas_bound.cpp)
target_link_libraries(personas_bound PRIVATE pernav::demos pernav::world2d)

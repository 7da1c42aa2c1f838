pernav_add_test(scene_generator_tests
  SOURCES scene_generator_test.cpp
  LIBS pernav::world2d pernav::common)

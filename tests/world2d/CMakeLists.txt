pernav_add_test(world2d_tests
  SOURCES scene_test.cpp grid_test.cpp episode_test.cpp scripted_test.cpp
  LIBS pernav::world2d pernav::common)

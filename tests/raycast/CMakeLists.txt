pernav_add_test(raycast_tests
  SOURCES raycast_test.cpp mesh_test.cpp
  LIBS pernav::raycast pernav::world2d pernav::world2d_testing pernav::common)

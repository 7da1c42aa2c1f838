pernav_add_test(scene_generator_tests
  SOURCES scene_generator_test.cpp
  LIBS pernav::world2d pernav::common)

pernav_add_test(heldout_scenes_tests
  SOURCES heldout_scenes_test.cpp
  LIBS pernav::world2d pernav::common)

pernav_add_test(generated_scenes_tests
  SOURCES generated_scenes_test.cpp
  LIBS pernav::world2d pernav::common)

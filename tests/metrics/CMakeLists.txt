pernav_add_test(metrics_frechet_test
  SOURCES frechet_known_test.cpp
  LIBS pernav::metrics pernav::common)
pernav_add_test(metrics_frechet_property_test
  SOURCES frechet_property_test.cpp
  LIBS pernav::metrics pernav::common)
pernav_add_test(metrics_social_test
  SOURCES social_test.cpp
  LIBS pernav::metrics)
pernav_add_test(metrics_deviation_trajectory_test
  SOURCES deviation_trajectory_test.cpp
  LIBS pernav::metrics pernav::common)

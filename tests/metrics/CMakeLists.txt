pernav_add_test(metrics_frechet_test
  SOURCES frechet_known_test.cpp
  LIBS pernav::metrics pernav::common)
pernav_add_test(metrics_frechet_property_test
  SOURCES frechet_property_test.cpp
  LIBS pernav::metrics pernav::common)

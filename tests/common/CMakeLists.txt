pernav_add_test(common_tests SOURCES common_test.cpp LIBS pernav::common)

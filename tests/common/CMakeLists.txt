pernav_add_test(common_tests SOURCES common_test.cpp LIBS pernav::common)
pernav_add_test(common_toml_tests SOURCES toml_test.cpp LIBS pernav::common)
pernav_add_test(common_binary_tests SOURCES binary_test.cpp LIBS pernav::common)

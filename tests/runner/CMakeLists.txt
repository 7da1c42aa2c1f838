pernav_add_test(runner_manifest_tests SOURCES manifest_test.cpp LIBS pernav::runner_core)

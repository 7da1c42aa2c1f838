pernav_add_test(logs_conformance_tests SOURCES conformance_test.cpp
  LIBS pernav::logs nlohmann_json::nlohmann_json)
pernav_add_test(logs_mcap_tests SOURCES mcap_test.cpp LIBS pernav::logs)

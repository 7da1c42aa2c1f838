pernav_add_test(claims_stats_test
  SOURCES stats_test.cpp
  LIBS pernav::claims pernav::common)
pernav_add_test(claims_format_test
  SOURCES format_test.cpp
  LIBS pernav::claims)
pernav_add_test(claims_evaluate_test
  SOURCES evaluate_test.cpp
  LIBS pernav::claims nlohmann_json::nlohmann_json)

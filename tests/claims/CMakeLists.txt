pernav_add_test(claims_stats_test
  SOURCES stats_test.cpp
  LIBS pernav::claims pernav::common)
pernav_add_test(claims_format_test
  SOURCES format_test.cpp
  LIBS pernav::claims)
pernav_add_test(claims_evaluate_test
  SOURCES evaluate_test.cpp
  LIBS pernav::claims nlohmann_json::nlohmann_json)
pernav_add_test(claims_coverage_test
  SOURCES coverage_test.cpp
  LIBS pernav::claims pernav::common)
# A measurement, not a test: coverage by number of seeds.
add_executable(claims_coverage claims_coverage.cpp)
target_link_libraries(claims_coverage PRIVATE pernav::claims pernav::common)
pernav_add_test(claims_paper_test
  SOURCES paper_claims_test.cpp
  LIBS pernav::claims pernav::common nlohmann_json::nlohmann_json)

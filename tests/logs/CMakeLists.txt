pernav_add_test(logs_conformance_tests SOURCES conformance_test.cpp
  LIBS pernav::logs nlohmann_json::nlohmann_json)
pernav_add_test(logs_mcap_tests SOURCES mcap_test.cpp LIBS pernav::logs)
pernav_add_test(logs_mutation_tests SOURCES mutation_test.cpp LIBS pernav::logs pernav::common)
# WritesCheckFilesThatReadBack is registered once, below, as the fixture of the Node checks.
pernav_add_test(logs_episode_tests SOURCES episode_test.cpp
  LIBS pernav::logs pernav::logs_testing pernav::common nlohmann_json::nlohmann_json
  EXCLUDE EpisodeLog.WritesCheckFilesThatReadBack)
pernav_add_test(logs_episode_reader_tests SOURCES episode_reader_test.cpp LIBS pernav::logs pernav::logs_testing pernav::common)

# The episode test leaves its files here for the Node check below.
set(PERNAV_LOGS_CHECK_DIR ${CMAKE_CURRENT_BINARY_DIR}/check-files)
target_compile_definitions(logs_episode_tests PRIVATE PERNAV_LOGS_CHECK_DIR="${PERNAV_LOGS_CHECK_DIR}")

# Checked by the official implementation (tests/logs/mcap-check; the project's
# test script runs `npm ci` there). The producer is the only registration of
# EpisodeLog.WritesCheckFilesThatReadBack, so the Node tests read files no
# other test is rewriting. Node is looked up when the tests run.
pernav_gtest_filter_test(NAME logs_check_files_produce
  TARGET logs_episode_tests FILTER EpisodeLog.WritesCheckFilesThatReadBack)
set_tests_properties(logs_check_files_produce PROPERTIES FIXTURES_SETUP logs_check_files LABELS logs)
pernav_tool_test(logs_mcap_check_official TOOLS node
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/mcap-check/check.mjs ${PERNAV_LOGS_CHECK_DIR})
set_tests_properties(logs_mcap_check_official PROPERTIES FIXTURES_REQUIRED logs_check_files LABELS logs TIMEOUT 120)
pernav_tool_test(logs_mcap_check_detects_flipped_byte TOOLS node
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/mcap-check/check.mjs --expect-fail ${PERNAV_LOGS_CHECK_DIR}-corrupt)
set_tests_properties(logs_mcap_check_detects_flipped_byte PROPERTIES FIXTURES_REQUIRED logs_check_files LABELS logs TIMEOUT 120)

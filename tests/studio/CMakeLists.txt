# The studio: its HTTP API against the real server (GoogleTest), and the real
# page in headless Chromium (playwright-core; needs `npm ci` here, which
# scripts/npm-ci.sh does).
pernav_add_test(studio_api_tests
  SOURCES api_test.cpp
  LIBS pernav::demos pernav::raycast pernav::world2d pernav::common nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
target_compile_definitions(studio_api_tests PRIVATE PERNAV_STUDIO_EXE="$<TARGET_FILE:runner>")
add_dependencies(studio_api_tests runner)

# The camera's frame hash at a pose and the index as load_all reads it, for the page test.
add_executable(studio_probe probe.cpp)
target_link_libraries(studio_probe PRIVATE pernav::demos pernav::raycast pernav::world2d pernav::common)

# Node and Chromium are looked up when the tests run (tests/need-tool.sh).
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
  message(WARNING "tests/studio/node_modules is missing: run scripts/npm-ci.sh before the studio page tests")
endif()
set(studio_page_args
  --studio $<TARGET_FILE:runner> --probe $<TARGET_FILE:studio_probe> --demos-preview $<TARGET_FILE:demos_preview>
  --source ${PROJECT_SOURCE_DIR})
pernav_tool_test(studio_page TOOLS node,chromium
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/page.test.mjs ${studio_page_args} --work ${CMAKE_CURRENT_BINARY_DIR}/page)
# Alone on the machine: the page's checks answer within the waits' limits.
set_tests_properties(studio_page PROPERTIES LABELS studio TIMEOUT 240 RUN_SERIAL TRUE)

# The same, then "train on it" through the real runner at the CI manifest's
# scale and the playback of its evaluation episodes (minutes, not seconds).
pernav_tool_test(studio_train TOOLS node,chromium
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/page.test.mjs ${studio_page_args} --work ${CMAKE_CURRENT_BINARY_DIR}/train
          --runner $<TARGET_FILE:runner>)
set_tests_properties(studio_train PROPERTIES LABELS studio TIMEOUT 1500 RUN_SERIAL TRUE)

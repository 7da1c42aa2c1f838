# The studio: its HTTP API against the real server (GoogleTest), and the real
# page in headless Chromium (playwright-core; needs `npm ci` here, which
# scripts/npm-ci.sh does).
pernav_add_test(studio_api_tests
  SOURCES api_test.cpp
  LIBS pernav::demos pernav::raycast pernav::world2d pernav::common nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
target_compile_definitions(studio_api_tests PRIVATE PERNAV_STUDIO_EXE="$<TARGET_FILE:pernav-studio>")
add_dependencies(studio_api_tests pernav-studio)

# The camera's frame hash at a pose and the index as load_all reads it, for the page test.
add_executable(studio_probe probe.cpp)
target_link_libraries(studio_probe PRIVATE pernav::demos pernav::raycast pernav::world2d pernav::common)

find_program(PERNAV_NODE node)
find_program(PERNAV_CHROMIUM NAMES chromium chromium-browser)
if(NOT PERNAV_NODE OR NOT PERNAV_CHROMIUM)
  message(WARNING "node or chromium not found: the studio page tests are not registered (scripts/install-deps.sh --tests)")
  return()
endif()
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
  message(WARNING "tests/studio/node_modules is missing: run scripts/npm-ci.sh before the studio page tests")
endif()
add_test(NAME studio_page
  COMMAND ${PERNAV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page.test.mjs
          --studio $<TARGET_FILE:pernav-studio> --probe $<TARGET_FILE:studio_probe> --demos-preview $<TARGET_FILE:demos_preview>
          --source ${PROJECT_SOURCE_DIR} --chromium ${PERNAV_CHROMIUM} --work ${CMAKE_CURRENT_BINARY_DIR}/page)
set_tests_properties(studio_page PROPERTIES LABELS studio TIMEOUT 240)

# The same, then "train on it" through the real runner at the CI manifest's
# scale and the playback of its evaluation episodes (minutes, not seconds).
if(TARGET runner)
  add_test(NAME studio_train
    COMMAND ${PERNAV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page.test.mjs
            --studio $<TARGET_FILE:pernav-studio> --probe $<TARGET_FILE:studio_probe> --demos-preview $<TARGET_FILE:demos_preview>
            --source ${PROJECT_SOURCE_DIR} --chromium ${PERNAV_CHROMIUM} --work ${CMAKE_CURRENT_BINARY_DIR}/train
            --runner $<TARGET_FILE:runner>)
  set_tests_properties(studio_train PROPERTIES LABELS studio TIMEOUT 1500)
endif()

# The report renderer (experiments/report, Node.js) on a synthetic analysis:
# fixture -> render -> headless Chromium check; malformed input; byte-identical repeats.
# Needs `npm ci` in experiments/report and tests/report (scripts/test.sh does it).
find_program(PERNAV_NODE node)
find_program(PERNAV_CHROMIUM NAMES chromium chromium-browser)
if(NOT PERNAV_NODE)
  message(WARNING "node not found: the report tests are not registered (scripts/install-deps.sh --tests installs it)")
  return()
endif()

set(report_src ${PROJECT_SOURCE_DIR}/experiments/report)
set(here ${CMAKE_CURRENT_SOURCE_DIR})
set(work ${CMAKE_CURRENT_BINARY_DIR})
foreach(dir ${report_src} ${here})
  if(NOT EXISTS ${dir}/node_modules)
    message(WARNING "${dir}/node_modules is missing: run `npm ci` there before the report tests")
  endif()
endforeach()

add_test(NAME report_fixture
  COMMAND ${PERNAV_NODE} ${here}/make-fixture.mjs ${work}/analysis 1)
set_tests_properties(report_fixture PROPERTIES FIXTURES_SETUP report_analysis LABELS report TIMEOUT 60)

add_test(NAME report_render
  COMMAND ${PERNAV_NODE} ${report_src}/render.mjs ${work}/analysis ${work}/out)
set_tests_properties(report_render PROPERTIES
  FIXTURES_REQUIRED report_analysis FIXTURES_SETUP report_page LABELS report TIMEOUT 60)

if(PERNAV_CHROMIUM)
  add_test(NAME report_browser
    COMMAND ${PERNAV_NODE} ${here}/check-page.mjs ${work}/analysis ${work}/out ${work}/report.png ${PERNAV_CHROMIUM})
  set_tests_properties(report_browser PROPERTIES
    FIXTURES_REQUIRED "report_analysis;report_page" LABELS report TIMEOUT 90)
else()
  message(WARNING "chromium not found: report_browser is not registered (scripts/install-deps.sh --tests installs it)")
endif()

add_test(NAME report_malformed
  COMMAND ${PERNAV_NODE} ${here}/malformed.mjs ${report_src}/render.mjs ${work}/analysis ${work}/malformed)
set_tests_properties(report_malformed PROPERTIES FIXTURES_REQUIRED report_analysis LABELS report TIMEOUT 60)

add_test(NAME report_reproducible
  COMMAND ${PERNAV_NODE} ${here}/reproducible.mjs ${here}/make-fixture.mjs ${report_src}/render.mjs
          ${work}/analysis ${work}/out ${work}/reproducible)
set_tests_properties(report_reproducible PROPERTIES
  FIXTURES_REQUIRED "report_analysis;report_page" LABELS report TIMEOUT 60)

add_test(NAME report_units COMMAND ${PERNAV_NODE} --test ${here}/tables.test.mjs)
set_tests_properties(report_units PROPERTIES LABELS report TIMEOUT 60)

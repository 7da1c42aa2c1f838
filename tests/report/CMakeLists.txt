# The report renderer (experiments/report, Node.js) on a synthetic analysis:
# fixture -> render -> headless Chromium checks; malformed input; byte-identical repeats.
# Needs `npm ci` in experiments/report and tests/report (scripts/test.sh does it).
# Node and Chromium are looked up when the tests run (pernav_tool_test).
set(report_src ${PROJECT_SOURCE_DIR}/experiments/report)
set(here ${CMAKE_CURRENT_SOURCE_DIR})
set(work ${CMAKE_CURRENT_BINARY_DIR})

# Three training seeds (the claims module's claims.json and aggregates.json, seeds on the rows).
pernav_tool_test(report_fixture TOOLS node
  COMMAND node ${here}/make-fixture.mjs ${work}/analysis 1 8 3)
set_tests_properties(report_fixture PROPERTIES FIXTURES_SETUP report_analysis LABELS report TIMEOUT 60)

pernav_tool_test(report_render TOOLS node
  COMMAND node ${report_src}/render.mjs ${work}/analysis ${work}/out)
set_tests_properties(report_render PROPERTIES
  FIXTURES_REQUIRED report_analysis FIXTURES_SETUP report_page LABELS report TIMEOUT 60)

pernav_tool_test(report_browser TOOLS node,chromium
  COMMAND node ${here}/check-page.mjs ${work}/analysis ${work}/out ${work}/report.png)
set_tests_properties(report_browser PROPERTIES FIXTURES_REQUIRED "report_analysis;report_page" LABELS report TIMEOUT 90)

# Equal metres per pixel in every trajectory cell, a colour per configuration, whole names.
pernav_tool_test(report_layout TOOLS node,chromium
  COMMAND node ${here}/check-layout.mjs ${work}/analysis ${work}/out ${work}/layout.png)
set_tests_properties(report_layout PROPERTIES FIXTURES_REQUIRED "report_analysis;report_page" LABELS report TIMEOUT 120)

pernav_tool_test(report_malformed TOOLS node
  COMMAND node ${here}/malformed.mjs ${report_src}/render.mjs ${work}/analysis ${work}/malformed)
set_tests_properties(report_malformed PROPERTIES FIXTURES_REQUIRED report_analysis LABELS report TIMEOUT 60)

pernav_tool_test(report_reproducible TOOLS node
  COMMAND node ${here}/reproducible.mjs ${here}/make-fixture.mjs ${report_src}/render.mjs
          ${work}/analysis ${work}/out ${work}/reproducible)
set_tests_properties(report_reproducible PROPERTIES FIXTURES_REQUIRED "report_analysis;report_page" LABELS report TIMEOUT 60)

pernav_tool_test(report_units TOOLS node
  COMMAND node --test ${here}/tables.test.mjs)
set_tests_properties(report_units PROPERTIES LABELS report TIMEOUT 60)

# One training seed: intervals over episodes, "one seed" notes.
pernav_tool_test(report_fixture_one_seed TOOLS node
  COMMAND node ${here}/make-fixture.mjs ${work}/analysis_one_seed 1 8 1)
set_tests_properties(report_fixture_one_seed PROPERTIES FIXTURES_SETUP report_analysis_one_seed LABELS report TIMEOUT 60)
pernav_tool_test(report_render_one_seed TOOLS node
  COMMAND node ${report_src}/render.mjs ${work}/analysis_one_seed ${work}/out_one_seed)
set_tests_properties(report_render_one_seed PROPERTIES
  FIXTURES_REQUIRED report_analysis_one_seed FIXTURES_SETUP report_page_one_seed LABELS report TIMEOUT 60)
pernav_tool_test(report_browser_one_seed TOOLS node,chromium
  COMMAND node ${here}/check-page.mjs ${work}/analysis_one_seed ${work}/out_one_seed ${work}/report_one_seed.png)
set_tests_properties(report_browser_one_seed PROPERTIES
  FIXTURES_REQUIRED "report_analysis_one_seed;report_page_one_seed" LABELS report TIMEOUT 90)

# check-page must catch a verdict drawn wrong, missing per-seed dots, a missing aggregate section and one-seed note,
# a wrong summed job time.
pernav_tool_test(report_browser_breaks TOOLS node,chromium
  COMMAND node ${here}/check-page-breaks.mjs ${work}/analysis_one_seed ${work}/out_one_seed ${work}/breaks)
set_tests_properties(report_browser_breaks PROPERTIES
  FIXTURES_REQUIRED "report_analysis_one_seed;report_page_one_seed" LABELS report TIMEOUT 300)

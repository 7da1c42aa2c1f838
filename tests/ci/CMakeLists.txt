# The CI manifest (experiments/ci.toml) end to end: every stage and
# configuration of the paper at a tiny scale, from a fresh run folder; its
# artifact hashes against experiments/ci.golden.json; a bit-exact replay of
# every episode of every job that logs episodes, and rewritten copies of a log
# of each stage; the real report in headless Chromium (the page and its
# layout); and a rerun that reuses everything.
set(ci_run ${CMAKE_CURRENT_BINARY_DIR}/ci-run)
set(ci_manifest ${PROJECT_SOURCE_DIR}/experiments/ci.toml)
set(PERNAV_CI_RUN_DIR ${ci_run} CACHE INTERNAL "run folder of the ci manifest test")

add_test(NAME ci_manifest_run
  COMMAND sh -c "rm -rf '${ci_run}' && '$<TARGET_FILE:runner>' run '${ci_manifest}' --out '${ci_run}' --plain")
set_tests_properties(ci_manifest_run PROPERTIES FIXTURES_SETUP ci_run LABELS ci TIMEOUT 900 RUN_SERIAL TRUE)

add_test(NAME ci_manifest_golden
  COMMAND $<TARGET_FILE:runner> golden ${ci_manifest} --out ${ci_run})
set_tests_properties(ci_manifest_golden PROPERTIES FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 60)

# ... and golden fails, naming the job, on copies of the run with a flipped byte or a forged hash.
add_test(NAME ci_manifest_golden_detects_tampering
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden-detects-tampering.sh $<TARGET_FILE:runner> ${ci_manifest} ${ci_run}
          ${CMAKE_CURRENT_BINARY_DIR}/golden-tampering)
set_tests_properties(ci_manifest_golden_detects_tampering PROPERTIES
  FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 120 RESOURCE_LOCK ci_run_folder)

add_executable(ci_replay_tests replay_test.cpp)
target_link_libraries(ci_replay_tests PRIVATE pernav::runner_core GTest::gtest GTest::gtest_main)
target_compile_definitions(ci_replay_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>" PERNAV_CI_RUN_DIR="${ci_run}"
  PERNAV_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(ci_replay_tests runner)
pernav_gtest_filter_test(NAME ci_manifest_replay TARGET ci_replay_tests FILTER "CiReplay.*")
set_tests_properties(ci_manifest_replay PROPERTIES FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 900)

add_executable(ci_personas_tests personas_test.cpp)
target_link_libraries(ci_personas_tests PRIVATE pernav::runner_core GTest::gtest GTest::gtest_main)
target_compile_definitions(ci_personas_tests PRIVATE
  PERNAV_CI_RUN_DIR="${ci_run}" PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pernav_gtest_filter_test(NAME ci_manifest_personas TARGET ci_personas_tests FILTER "CiPersonas.*")
set_tests_properties(ci_manifest_personas PROPERTIES FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 120)

add_test(NAME ci_manifest_rerun_reuses_everything
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rerun-reuses-everything.sh $<TARGET_FILE:runner> ${ci_manifest} ${ci_run})
set_tests_properties(ci_manifest_rerun_reuses_everything PROPERTIES
  FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 120 RESOURCE_LOCK ci_run_folder)

# The real report in Chromium: the page's checks, then its layout (one scale
# for every trajectory cell, a colour per configuration, whole names).
pernav_tool_test(ci_manifest_report_browser TOOLS node,chromium
  COMMAND node ${PROJECT_SOURCE_DIR}/tests/report/check-page.mjs ${ci_run}/report-input ${ci_run}/report
          ${CMAKE_CURRENT_BINARY_DIR}/ci-report.png)
set_tests_properties(ci_manifest_report_browser PROPERTIES FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 120 RESOURCE_LOCK ci_run_folder)
pernav_tool_test(ci_manifest_report_layout TOOLS node,chromium
  COMMAND node ${PROJECT_SOURCE_DIR}/tests/report/check-layout.mjs ${ci_run}/report-input ${ci_run}/report
          ${CMAKE_CURRENT_BINARY_DIR}/ci-layout.png)
set_tests_properties(ci_manifest_report_layout PROPERTIES FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 120 RESOURCE_LOCK ci_run_folder)

# The Foxglove layout shipped with the logs (logs/foxglove) against every
# episode log of the ci run, each by itself: its topics, schemas, frames and
# plot paths exist.
pernav_tool_test(ci_manifest_foxglove_layout TOOLS node
  COMMAND sh -c "node '${PROJECT_SOURCE_DIR}/tests/logs/mcap-check/layout.mjs' '${PROJECT_SOURCE_DIR}/logs/foxglove/pernav-episode.layout.json' '${ci_run}'/artifacts/*/*/episodes.mcap")
set_tests_properties(ci_manifest_foxglove_layout PROPERTIES FIXTURES_REQUIRED ci_run LABELS "ci;logs" TIMEOUT 120)

# The quick and paper manifests are too long for the test command; they must
# at least load and plan (every key known, every file present).
foreach(manifest quick paper personas generalization)
  add_test(NAME ${manifest}_manifest_plans
    COMMAND $<TARGET_FILE:runner> status ${PROJECT_SOURCE_DIR}/experiments/${manifest}.toml
            --out ${CMAKE_CURRENT_BINARY_DIR}/${manifest}-plan)
  set_tests_properties(${manifest}_manifest_plans PROPERTIES LABELS ci TIMEOUT 60)
endforeach()

# The same manifest with the kernels' narrow path forced (PERNAV_ISA=avx2):
# the fixed-order kernels give the AVX-512 path's bits, so the same golden
# file holds (learn/README.md).
set(ci_run_avx2 ${CMAKE_CURRENT_BINARY_DIR}/ci-run-avx2)
add_test(NAME ci_manifest_avx2_golden
  COMMAND sh -c "rm -rf '${ci_run_avx2}' && PERNAV_ISA=avx2 '$<TARGET_FILE:runner>' run '${ci_manifest}' --out '${ci_run_avx2}' --plain --quiet && '$<TARGET_FILE:runner>' golden '${ci_manifest}' --out '${ci_run_avx2}'")
set_tests_properties(ci_manifest_avx2_golden PROPERTIES LABELS ci TIMEOUT 900)

# The generalization experiment at ci scale (experiments/generalization_ci.toml,
# issue 37): its arms, held-out evaluations and claims, every artifact against
# generalization_ci.golden.json.
set(gen_ci_manifest ${PROJECT_SOURCE_DIR}/experiments/generalization_ci.toml)
set(gen_ci_run ${CMAKE_CURRENT_BINARY_DIR}/generalization-ci-run)
add_test(NAME generalization_ci_manifest_golden
  COMMAND sh -c "rm -rf '${gen_ci_run}' && '$<TARGET_FILE:runner>' run '${gen_ci_manifest}' --out '${gen_ci_run}' --plain --quiet && '$<TARGET_FILE:runner>' golden '${gen_ci_manifest}' --out '${gen_ci_run}'")
set_tests_properties(generalization_ci_manifest_golden PROPERTIES LABELS ci TIMEOUT 600)

add_test(NAME ci_manifest_report_links_search_page
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report-links-search-page.sh $<TARGET_FILE:runner> ${ci_manifest} ${ci_run}
          ${CMAKE_CURRENT_BINARY_DIR}/search-page)
set_tests_properties(ci_manifest_report_links_search_page PROPERTIES
  FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 300 RESOURCE_LOCK ci_run_folder)

pernav_add_test(runner_manifest_tests SOURCES manifest_test.cpp LIBS pernav::runner_core)
pernav_add_test(runner_machinery_tests SOURCES machinery_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_machinery_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TEST_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/machinery.toml")
add_dependencies(runner_machinery_tests runner)

# A real episode log (runner sim) checked by the official MCAP implementation.
# The test that writes it is registered once, as the check's fixture (it
# removes what the check reads before writing it again).
pernav_add_test(runner_sim_log_tests SOURCES sim_log_test.cpp LIBS pernav::runner_core
  EXCLUDE SimLog.CountsFollowFromTheEpisodeTable)
set(PERNAV_SIM_CHECK_DIR ${CMAKE_CURRENT_BINARY_DIR}/sim-check)
target_compile_definitions(runner_sim_log_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>" PERNAV_SIM_CHECK_DIR="${PERNAV_SIM_CHECK_DIR}")
add_dependencies(runner_sim_log_tests runner)
pernav_gtest_filter_test(NAME runner_sim_log_produce TARGET runner_sim_log_tests FILTER SimLog.CountsFollowFromTheEpisodeTable)
set_tests_properties(runner_sim_log_produce PROPERTIES FIXTURES_SETUP runner_sim_log LABELS runner)
pernav_tool_test(runner_sim_log_official_check TOOLS node
  COMMAND node ${PROJECT_SOURCE_DIR}/tests/logs/mcap-check/check.mjs ${PERNAV_SIM_CHECK_DIR})
set_tests_properties(runner_sim_log_official_check PROPERTIES
  FIXTURES_REQUIRED runner_sim_log LABELS runner TIMEOUT 120)

pernav_add_test(runner_episode_golden_tests SOURCES episode_golden_test.cpp LIBS pernav::runner_core)

# The TD3 data controller through run_local: training, sim jobs driven by it, replay.
pernav_add_test(runner_datactl_tests SOURCES datactl_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_datactl_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TEST_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/datactl.toml")
add_dependencies(runner_datactl_tests runner)
pernav_add_test(runner_predictor_tests SOURCES predictor_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_predictor_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_PREDICTOR_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/predictor.toml")
add_dependencies(runner_predictor_tests runner)

pernav_add_test(runner_png_tests SOURCES png_test.cpp LIBS pernav::runner_core PkgConfig::SPNG)

# Issue 14: a short training whose validation success must rise, its curves in
# validation.csv and on the MCAP log, the validation set apart from the evaluation's.
pernav_add_test(runner_learning_tests SOURCES learning_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_learning_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_LEARNING_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/learning.toml"
  PERNAV_QUICK_MANIFEST="${PROJECT_SOURCE_DIR}/experiments/quick.toml")
add_dependencies(runner_learning_tests runner)

# Replay against rewritten copies of a real sim job's log.
pernav_add_test(runner_replay_tests SOURCES replay_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_replay_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TEST_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/machinery.toml")
add_dependencies(runner_replay_tests runner)

# The run folder: index.json, status --jobs and its exit code, interrupted jobs,
# the lock, the ETA, compare, recover, --version, help, runner sim elsewhere.
# CiRun.* reads the ci manifest's run, so it is registered with its fixture.
pernav_add_test(runner_run_folder_tests SOURCES run_folder_test.cpp LIBS pernav::runner_core pernav::logs
  EXCLUDE CiRun.*)
target_include_directories(runner_run_folder_tests PRIVATE ${PROJECT_SOURCE_DIR}/runner/engine/src)
target_compile_definitions(runner_run_folder_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TEST_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/machinery.toml"
  PERNAV_CI_RUN_DIR="${PERNAV_CI_RUN_DIR}")
add_dependencies(runner_run_folder_tests runner)
pernav_gtest_filter_test(NAME ci_manifest_index_status_compare TARGET runner_run_folder_tests FILTER "CiRun.*")
set_tests_properties(ci_manifest_index_status_compare PROPERTIES
  FIXTURES_REQUIRED ci_run LABELS ci TIMEOUT 300 RESOURCE_LOCK ci_run_folder)

# Issue 14: hindsight relabelling of training episodes (train.hindsight_goals).
pernav_add_test(runner_hindsight_tests SOURCES hindsight_test.cpp LIBS pernav::runner_core)
pernav_add_test(runner_variants_plan_tests SOURCES variants_plan_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_variants_plan_tests PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

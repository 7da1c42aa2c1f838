# runner tune: the [tune] checks in process; the searches through the real
# `runner` binary (each evaluation is jobs of the local backend).
pernav_add_test(runner_tune_tests SOURCES tune_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_tune_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TUNE_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(runner_tune_tests runner)

# A search of real ci-scale trainings (experiments/tune_ci.toml), killed with
# -9 and resumed, against its golden trace.
add_test(NAME tune_ci_golden_trace
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci-trace.sh $<TARGET_FILE:runner> ${PROJECT_SOURCE_DIR}/experiments/tune_ci.toml
          ${PROJECT_SOURCE_DIR}/experiments/tune_ci.trace.csv ${CMAKE_CURRENT_BINARY_DIR}/tune-ci)
set_tests_properties(tune_ci_golden_trace PROPERTIES LABELS ci TIMEOUT 600)

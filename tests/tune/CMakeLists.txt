# runner tune: the [tune] checks in process; the searches through the real
# `runner` binary (each evaluation is jobs of the local backend).
pernav_add_test(runner_tune_tests SOURCES tune_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_tune_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TUNE_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(runner_tune_tests runner)

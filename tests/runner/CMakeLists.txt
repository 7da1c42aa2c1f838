pernav_add_test(runner_manifest_tests SOURCES manifest_test.cpp LIBS pernav::runner_core)
pernav_add_test(runner_machinery_tests SOURCES machinery_test.cpp LIBS pernav::runner_core)
target_compile_definitions(runner_machinery_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_TEST_MANIFEST="${CMAKE_CURRENT_SOURCE_DIR}/data/machinery.toml")
add_dependencies(runner_machinery_tests runner)

# The Slurm backend on a real one-node cluster: a CTest fixture starts it
# (scripts/slurm-start.sh, installing slurm-wlm and munge if missing) with its
# state under this build folder, and stops exactly its daemons afterwards.
# The manifest both backends run, from one place:
set(PERNAV_SLURM_MANIFEST ${PROJECT_SOURCE_DIR}/experiments/ci.toml)
set(PERNAV_SLURM_STATE ${CMAKE_CURRENT_BINARY_DIR}/cluster)

add_executable(slurm_backend_tests slurm_test.cpp)
target_link_libraries(slurm_backend_tests PRIVATE pernav::runner_core GTest::gtest GTest::gtest_main)
target_compile_definitions(slurm_backend_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_SLURM_MANIFEST="${PERNAV_SLURM_MANIFEST}"
  PERNAV_FAILING_MANIFEST="${PROJECT_SOURCE_DIR}/tests/runner/data/machinery.toml"
  PERNAV_SLURM_CONF="${PERNAV_SLURM_STATE}/slurm.conf"
  PERNAV_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(slurm_backend_tests runner)
# Not pernav_add_test: every test needs the cluster fixture and its SLURM_CONF.
gtest_discover_tests(slurm_backend_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slurm_backend_tests FIXTURES_REQUIRED pernav_slurm_cluster
  ENVIRONMENT SLURM_CONF=${PERNAV_SLURM_STATE}/slurm.conf TIMEOUT 900)

add_test(NAME slurm_cluster_start COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-start.sh ${PERNAV_SLURM_STATE})
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP pernav_slurm_cluster
  LABELS slurm_backend_tests TIMEOUT 600)
add_test(NAME slurm_cluster_stop COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-stop.sh ${PERNAV_SLURM_STATE})
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP pernav_slurm_cluster
  LABELS slurm_backend_tests TIMEOUT 120)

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
# The two clusters' starts take turns: each looks for free ports (6817 and
# up) and binds them later, so two at once can pick the same ones.
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP pernav_slurm_cluster
  RESOURCE_LOCK pernav_slurm_ports LABELS slurm_backend_tests TIMEOUT 600)
add_test(NAME slurm_cluster_stop COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-stop.sh ${PERNAV_SLURM_STATE})
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP pernav_slurm_cluster
  LABELS slurm_backend_tests TIMEOUT 120)

# The same backend on a two-node cluster (scripts/slurm-start.sh --nodes 2):
# jobs spread over both nodes, and a node lost mid-run. Its own fixture and
# state folder; its tests take turns (RESOURCE_LOCK): they share their local
# reference run, and one node's loss must not land under the other's run.
set(PERNAV_SLURM_STATE2 ${CMAKE_CURRENT_BINARY_DIR}/cluster2)
add_executable(slurm_cluster_tests cluster_test.cpp)
target_link_libraries(slurm_cluster_tests PRIVATE pernav::runner_core GTest::gtest GTest::gtest_main)
target_compile_definitions(slurm_cluster_tests PRIVATE
  PERNAV_RUNNER_EXE="$<TARGET_FILE:runner>"
  PERNAV_SLURM_MANIFEST="${PERNAV_SLURM_MANIFEST}"
  PERNAV_SLURM_CONF="${PERNAV_SLURM_STATE2}/slurm.conf"
  PERNAV_CLUSTER_STATE="${PERNAV_SLURM_STATE2}"
  PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PERNAV_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs2")
add_dependencies(slurm_cluster_tests runner)
gtest_discover_tests(slurm_cluster_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slurm_backend_tests FIXTURES_REQUIRED pernav_slurm_cluster2
  RESOURCE_LOCK pernav_slurm ENVIRONMENT SLURM_CONF=${PERNAV_SLURM_STATE2}/slurm.conf TIMEOUT 900)

add_test(NAME slurm_cluster2_start
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm-start.sh --nodes 2 ${PERNAV_SLURM_STATE2})
set_tests_properties(slurm_cluster2_start PROPERTIES FIXTURES_SETUP pernav_slurm_cluster2
  RESOURCE_LOCK pernav_slurm_ports LABELS slurm_backend_tests TIMEOUT 600)
# Stops the cluster and fails if any process it started is left.
add_test(NAME slurm_cluster2_stop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stop-leaves-nothing.sh ${PROJECT_SOURCE_DIR} ${PERNAV_SLURM_STATE2})
set_tests_properties(slurm_cluster2_stop PROPERTIES FIXTURES_CLEANUP pernav_slurm_cluster2
  LABELS slurm_backend_tests TIMEOUT 120)

# A state folder behind a mode-700 folder: refused, nothing started.
add_test(NAME slurm_start_refuses_untraversable_state
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/refuses-private-state.sh ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/private-state)
set_tests_properties(slurm_start_refuses_untraversable_state PROPERTIES LABELS slurm_backend_tests TIMEOUT 120)

# The Python module's tests: Debian's pytest under Debian's python3, the
# module from the build (python/). ci_run/ re-drives the ci run's logged eval
# episodes and examples/ runs examples/python/ on the ci run: both need its
# fixture (and the folder unchanged while they read it: the lock of the
# tests that rewrite it); the rest needs only the build.
if(NOT PERNAV_BUILD_PYTHON)
  return()
endif()
# No cache or bytecode is written into the source tree.
set(pytest /usr/bin/python3 -m pytest -q -p no:cacheprovider)
set(python_env "PYTHONPATH=${PERNAV_PYTHON_DIR}" PYTHONDONTWRITEBYTECODE=1)

add_test(NAME python_env_tests
  COMMAND ${pytest} ${CMAKE_CURRENT_SOURCE_DIR} --ignore=${CMAKE_CURRENT_SOURCE_DIR}/ci_run
    --ignore=${CMAKE_CURRENT_SOURCE_DIR}/examples)
set_tests_properties(python_env_tests PROPERTIES ENVIRONMENT "${python_env}" LABELS python TIMEOUT 300)

add_test(NAME python_ci_redrive COMMAND ${pytest} ${CMAKE_CURRENT_SOURCE_DIR}/ci_run)
set_tests_properties(python_ci_redrive PROPERTIES
  ENVIRONMENT "${python_env};PERNAV_CI_RUN_DIR=${PERNAV_CI_RUN_DIR}"
  FIXTURES_REQUIRED ci_run LABELS "python;ci" TIMEOUT 600 RESOURCE_LOCK ci_run_folder)

# PyTorch and matplotlib (python3-torch, python3-matplotlib): a missing one
# fails the test naming the package.
add_test(NAME python_examples COMMAND ${pytest} ${CMAKE_CURRENT_SOURCE_DIR}/examples)
set_tests_properties(python_examples PROPERTIES
  ENVIRONMENT "${python_env};PERNAV_CI_RUN_DIR=${PERNAV_CI_RUN_DIR}"
  FIXTURES_REQUIRED ci_run LABELS "python;ci" TIMEOUT 900 RESOURCE_LOCK ci_run_folder)

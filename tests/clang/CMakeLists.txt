# The ci manifest with the runner built by Debian's clang++ 14 (a tree of its
# own, the runner target only: scripts/clang-ci.sh), against the same golden
# file as the g++ build's run (tests/ci). Where they differ, the test names the
# first artifact that differs and its first file that differs from the g++ run.
# clang is looked up when the test runs: configuring never needs it.
set(PERNAV_CLANG_BUILD_DIR ${PROJECT_SOURCE_DIR}/build-clang CACHE PATH
  "build tree of the clang++ 14 runner (scripts/clang-ci.sh --build-dir)")
if(NOT PERNAV_CI_RUN_DIR)
  message(FATAL_ERROR "tests/clang needs PERNAV_CI_RUN_DIR from tests/ci")
endif()

add_executable(ci_first_difference first_difference.cpp)
target_link_libraries(ci_first_difference PRIVATE nlohmann_json::nlohmann_json)

add_test(NAME ci_manifest_clang_golden
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/clang-golden.sh ${PERNAV_CLANG_BUILD_DIR}
          ${PROJECT_SOURCE_DIR}/experiments/ci.toml ${CMAKE_CURRENT_BINARY_DIR}/ci-run-clang ${PERNAV_CI_RUN_DIR}
          $<TARGET_FILE:ci_first_difference>)
# RUN_SERIAL as ci_manifest_run: the run takes every core.
set_tests_properties(ci_manifest_clang_golden PROPERTIES
  FIXTURES_REQUIRED ci_run LABELS "ci;clang" TIMEOUT 1500 RUN_SERIAL TRUE)

# One sub-folder of tests per module; each owns its CMakeLists.txt.
# pernav_add_test(NAME SOURCES... LIBS ... [EXCLUDE TEST...]) builds a GoogleTest
# binary and registers its tests with CTest, each once: a test named in EXCLUDE
# is left to a registration of its own (a fixture that runs it by filter).
function(pernav_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;EXCLUDE" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PERNAV_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  set(filter "*")
  if(T_EXCLUDE)
    list(JOIN T_EXCLUDE ":" excluded)
    set(filter "*-${excluded}")
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    TEST_FILTER "${filter}" DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${name}")
endfunction()

# pernav_gtest_filter_test(NAME name TARGET binary FILTER pattern) registers
# `binary --gtest_filter=pattern` as the test NAME (a fixture's producer that
# runs its tests by filter) and fails it when no test ran. GoogleTest 1.12 has
# no flag for that: a filter that matches nothing exits 0 after printing
# "[==========] Running 0 tests from 0 test suites."; FAIL_REGULAR_EXPRESSION
# fails on that line, and otherwise the exit code decides as usual (not
# "[  PASSED  ] 0 tests.", which a run whose only test failed prints too). Set
# further properties with set_tests_properties(name ...), leaving
# FAIL_REGULAR_EXPRESSION alone.
function(pernav_gtest_filter_test)
  cmake_parse_arguments(T "" "NAME;TARGET;FILTER" "" ${ARGN})
  if(NOT T_NAME OR NOT T_TARGET OR NOT T_FILTER OR T_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "usage: pernav_gtest_filter_test(NAME name TARGET binary FILTER pattern), got: ${ARGN}")
  endif()
  add_test(NAME ${T_NAME} COMMAND ${T_TARGET} --gtest_filter=${T_FILTER})
  set_tests_properties(${T_NAME} PROPERTIES FAIL_REGULAR_EXPRESSION
    "\\[==========\\] Running 0 tests from ")
endfunction()

# pernav_tool_test(NAME TOOLS node[,chromium] COMMAND node ARGS...) registers a
# test whose tools are looked up when it runs (tests/need-tool.sh), not when the
# build is configured: a tool installed later is found, a missing one fails the
# test with its name and the package to install.
function(pernav_tool_test name)
  cmake_parse_arguments(T "" "TOOLS" "COMMAND" ${ARGN})
  add_test(NAME ${name} COMMAND bash ${PROJECT_SOURCE_DIR}/tests/need-tool.sh ${T_TOOLS} -- ${T_COMMAND})
endfunction()

# Every tool a test needs, in one test: its failure names what to install.
pernav_tool_test(test_tools_found TOOLS node,chromium COMMAND true)
set_tests_properties(test_tools_found PROPERTIES LABELS "report;logs;ci")

file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT children)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()

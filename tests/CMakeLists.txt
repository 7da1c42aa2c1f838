# One sub-folder of tests per module; each owns its CMakeLists.txt.
# pernav_add_test(NAME SOURCES... LIBS ...) builds a GoogleTest binary and
# registers its tests with CTest.
function(pernav_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PERNAV_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${name}")
endfunction()

file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT children)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()

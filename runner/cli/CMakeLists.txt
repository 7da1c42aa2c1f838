# The runner program: one file per command group, registered in main.cpp.
add_executable(runner
  compare.cpp
  frechet.cpp
  golden.cpp
  main.cpp
  recover.cpp
  replay.cpp
  run.cpp
  personas.cpp
  scenes.cpp
  status.cpp
  sim.cpp
  studio.cpp
  tune.cpp
  version.cpp)
target_link_libraries(runner PRIVATE pernav::runner_pipeline pernav::runner_engine pernav::studio)
if(TARGET pernav_metrics)
  target_link_libraries(runner PRIVATE pernav::metrics)
endif()
target_link_libraries(runner PRIVATE pernav::personas)
# Where scripts and the READMEs expect it: build/runner/runner.
set_target_properties(runner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/runner)

# runner --version: the code (git describe when the build is configured; the
# project version without git) and how it was compiled.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE pernav_git_describe
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE pernav_git_result)
if(NOT pernav_git_result EQUAL 0 OR pernav_git_describe STREQUAL "")
  set(pernav_git_describe "unknown (not a git checkout)")
endif()
get_directory_property(pernav_compile_options COMPILE_OPTIONS)
list(JOIN pernav_compile_options " " pernav_compile_options)
string(TOUPPER "${CMAKE_BUILD_TYPE}" pernav_build_type_upper)
if(PERNAV_NATIVE)
  set(pernav_march "-march=native")
else()
  set(pernav_march "-march=x86-64-v3")
endif()
target_compile_definitions(runner PRIVATE
  PERNAV_VERSION="${PROJECT_VERSION}"
  PERNAV_GIT_DESCRIBE="${pernav_git_describe}"
  PERNAV_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  PERNAV_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  PERNAV_BUILD_MARCH="${pernav_march}"
  PERNAV_BUILD_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${pernav_build_type_upper}} ${pernav_compile_options}"
  PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

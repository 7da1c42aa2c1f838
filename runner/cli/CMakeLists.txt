# The runner program: one file per command group, registered in main.cpp.
add_executable(runner
  frechet.cpp
  golden.cpp
  main.cpp
  replay.cpp
  run.cpp
  sim.cpp
  studio.cpp
  tune.cpp)
target_link_libraries(runner PRIVATE pernav::runner_pipeline pernav::runner_engine pernav::studio)
if(TARGET pernav_metrics)
  target_link_libraries(runner PRIVATE pernav::metrics)
endif()
# Where scripts and the READMEs expect it: build/runner/runner.
set_target_properties(runner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/runner)

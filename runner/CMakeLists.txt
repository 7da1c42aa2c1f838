# runner: two rooms and the commands. engine/ (reproducible jobs: manifests,
# the job graph, artifacts, backends) knows nothing about robots; pipeline/
# (the navigation stages) uses the engine; cli/ is the program over both.
# Dependencies point one way: cli -> pipeline -> engine.
add_subdirectory(engine)
add_subdirectory(pipeline)
add_subdirectory(cli)

# What tests and benchmarks link: both rooms, with the pipeline's private
# headers, since they drive the stages' parts directly.
add_library(pernav_runner_core INTERFACE)
target_link_libraries(pernav_runner_core INTERFACE pernav::runner_engine pernav::runner_pipeline)
target_include_directories(pernav_runner_core INTERFACE pipeline/src)
add_library(pernav::runner_core ALIAS pernav_runner_core)

# The reproducible-job engine: nothing here knows a robot.
add_library(pernav_runner_engine STATIC
  src/backend_common.cpp
  src/backend_local.cpp
  src/backend_slurm.cpp
  src/golden.cpp
  src/graph.cpp
  src/manifest.cpp
  src/progress.cpp
  src/run_folder.cpp
  src/stage.cpp)
target_include_directories(pernav_runner_engine PUBLIC include PRIVATE src)
target_link_libraries(pernav_runner_engine
  PUBLIC pernav::common nlohmann_json::nlohmann_json CLI11::CLI11
  PRIVATE tomlplusplus::tomlplusplus)
add_library(pernav::runner_engine ALIAS pernav_runner_engine)

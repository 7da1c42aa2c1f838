pernav_add_test(metrics_frechet_test
  SOURCES frechet_known_test.cpp
  LIBS pernav::metrics pernav::common)
pernav_add_test(metrics_frechet_property_test
  SOURCES frechet_property_test.cpp
  LIBS pernav::metrics pernav::common)
pernav_add_test(metrics_social_test
  SOURCES social_test.cpp
  LIBS pernav::metrics)
pernav_add_test(metrics_deviation_trajectory_test
  SOURCES deviation_trajectory_test.cpp
  LIBS pernav::metrics pernav::common)
# The runner's sub-command, compiled here on its own so that it is tested
# without the rest of the runner.
pernav_add_test(metrics_cmd_frechet_test
  SOURCES cmd_frechet_test.cpp ${PROJECT_SOURCE_DIR}/runner/cli/frechet.cpp
  LIBS pernav::metrics CLI11::CLI11)
target_include_directories(metrics_cmd_frechet_test PRIVATE ${PROJECT_SOURCE_DIR}/runner/cli)
pernav_add_test(metrics_plot_csv_test
  SOURCES plot_csv_test.cpp
  LIBS pernav::metrics)
pernav_add_test(metrics_passing_test
  SOURCES passing_test.cpp
  LIBS pernav::metrics)

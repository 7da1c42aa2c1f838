add_executable(metrics_bench bench_metrics.cpp)
target_link_libraries(metrics_bench PRIVATE pernav::metrics pernav::common)

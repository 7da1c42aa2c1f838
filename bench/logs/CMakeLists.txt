add_executable(logs_bench logs_bench.cpp)
target_link_libraries(logs_bench PRIVATE pernav::logs pernav::logs_testing)

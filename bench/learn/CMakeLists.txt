add_executable(learn_bench learn_bench.cpp)
target_link_libraries(learn_bench PRIVATE pernav::learn)

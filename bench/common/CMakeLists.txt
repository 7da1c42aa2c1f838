find_package(ZLIB REQUIRED)
add_executable(hash_bench hash_bench.cpp)
target_link_libraries(hash_bench PRIVATE pernav::common pernav::logs ZLIB::ZLIB)

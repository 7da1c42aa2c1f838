add_executable(world2d_bench world2d_bench.cpp)
target_link_libraries(world2d_bench PRIVATE pernav::world2d pernav::common)
target_compile_definitions(world2d_bench PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

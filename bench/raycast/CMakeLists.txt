add_executable(raycast_bench raycast_bench.cpp)
# The bare Embree loop it compares against needs Embree itself; the in-code
# living room (used when experiments/scenes is missing) is world2d's testing scene.
target_compile_definitions(raycast_bench PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(raycast_bench PRIVATE pernav::raycast pernav::world2d pernav::world2d_testing pernav::common embree)

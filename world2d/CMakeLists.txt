add_library(pernav_world2d STATIC
  src/episode.cpp
  src/geometry.cpp
  src/grid.cpp
  src/pedestrian.cpp
  src/scene_generator.cpp
  src/scene_loader.cpp
  src/scripted.cpp)
target_include_directories(pernav_world2d PUBLIC include PRIVATE src)
target_link_libraries(pernav_world2d
  PUBLIC pernav::common
  PRIVATE box2d::box2d SUNDIALS::arkode SUNDIALS::nvecserial tomlplusplus::tomlplusplus)
add_library(pernav::world2d ALIAS pernav_world2d)

# Scenes built in code with known geometry, for the tests and the benchmarks;
# not part of the library.
add_library(pernav_world2d_testing INTERFACE)
target_include_directories(pernav_world2d_testing INTERFACE testing/include)
target_link_libraries(pernav_world2d_testing INTERFACE pernav::world2d)
add_library(pernav::world2d_testing ALIAS pernav_world2d_testing)

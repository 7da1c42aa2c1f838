add_library(pernav_demos STATIC
  src/drive.cpp
  src/loader.cpp
  src/spline.cpp
  src/svg.cpp)
target_include_directories(pernav_demos PUBLIC include PRIVATE src)
target_link_libraries(pernav_demos
  PUBLIC pernav::world2d pernav::common
  PRIVATE tomlplusplus::tomlplusplus)
add_library(pernav::demos ALIAS pernav_demos)

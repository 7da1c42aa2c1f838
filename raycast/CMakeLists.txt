add_library(pernav_raycast STATIC
  src/mesh.cpp
  src/depth_camera.cpp
  src/dropout.cpp)
target_include_directories(pernav_raycast PUBLIC include)
# Embree stays private: the public headers do not include it.
target_link_libraries(pernav_raycast PUBLIC pernav::world2d pernav::common PRIVATE embree)
add_library(pernav::raycast ALIAS pernav_raycast)

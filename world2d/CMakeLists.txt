# Placeholder until world2d's sources land: the scene contract is header-only.
add_library(pernav_world2d INTERFACE)
target_include_directories(pernav_world2d INTERFACE include)
add_library(pernav::world2d ALIAS pernav_world2d)

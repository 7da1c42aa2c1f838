add_library(pernav_personas STATIC
  src/generate.cpp
  src/plan.cpp
  src/spec.cpp)
target_include_directories(pernav_personas PUBLIC include PRIVATE src)
target_link_libraries(pernav_personas
  PUBLIC pernav::demos pernav::metrics pernav::world2d pernav::common
  PRIVATE tomlplusplus::tomlplusplus)
add_library(pernav::personas ALIAS pernav_personas)

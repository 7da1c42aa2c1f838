add_library(pernav_claims STATIC
  src/aggregates.cpp
  src/cells.cpp
  src/evaluate.cpp
  src/output.cpp
  src/parse.cpp
  src/stats.cpp)
target_include_directories(pernav_claims PUBLIC include PRIVATE src)
target_link_libraries(pernav_claims
  PUBLIC pernav::common
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
add_library(pernav::claims ALIAS pernav_claims)

add_library(pernav_metrics STATIC
  src/free_space.cpp
  src/frechet.cpp
  src/social.cpp
  src/passing.cpp
  src/plot.cpp
  src/csv.cpp)
target_include_directories(pernav_metrics PUBLIC include PRIVATE src)
add_library(pernav::metrics ALIAS pernav_metrics)

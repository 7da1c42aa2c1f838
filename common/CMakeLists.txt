add_library(pernav_common STATIC src/hash.cpp src/rng.cpp)
target_include_directories(pernav_common PUBLIC include)
add_library(pernav::common ALIAS pernav_common)

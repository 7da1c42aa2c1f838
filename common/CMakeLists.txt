add_library(pernav_common STATIC src/hash.cpp src/rng.cpp src/toml.cpp src/binary.cpp)
target_include_directories(pernav_common PUBLIC include)
target_link_libraries(pernav_common PUBLIC tomlplusplus::tomlplusplus)
add_library(pernav::common ALIAS pernav_common)

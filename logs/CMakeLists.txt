# MCAP logs (docs/design.md section 7): our own writer and reader, and the episode topics.
set(PERNAV_LOGS_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/crc32.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/episode.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/episode_reader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/reader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/writer.cpp)

add_library(pernav_logs STATIC ${PERNAV_LOGS_SOURCES})
target_include_directories(pernav_logs PUBLIC include)
target_link_libraries(pernav_logs PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 nlohmann_json::nlohmann_json pernav::common)
add_library(pernav::logs ALIAS pernav_logs)

# libFuzzer target for the reader: configure a separate build directory with
# CC=clang CXX=clang++ -DPERNAV_FUZZ=ON. The library's sources are compiled
# into the target so that they carry the coverage instrumentation.
if(PERNAV_FUZZ)
  add_executable(logs_reader_fuzz fuzz/reader_fuzz.cpp ${PERNAV_LOGS_SOURCES})
  target_include_directories(logs_reader_fuzz PRIVATE include)
  target_compile_options(logs_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(logs_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(logs_reader_fuzz PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 nlohmann_json::nlohmann_json pernav::common)
endif()

# Synthetic episode content (a room, depth frames) for the tests and the
# benchmark; not part of the library.
add_library(pernav_logs_testing INTERFACE)
target_include_directories(pernav_logs_testing INTERFACE testing/include)
target_link_libraries(pernav_logs_testing INTERFACE pernav::logs)
add_library(pernav::logs_testing ALIAS pernav_logs_testing)

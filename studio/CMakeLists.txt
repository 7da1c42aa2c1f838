# The demonstration studio: an HTTP server (Debian's cpp-httplib, a header
# plus a shared library built with OpenSSL, zlib and Brotli, hence the
# pkg-config flags) and its page under web/.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(pernav_studio STATIC
  src/server.cpp
  src/api.cpp
  src/demo_text.cpp
  src/training.cpp
  src/mcap_episodes.cpp)
target_include_directories(pernav_studio PUBLIC include PRIVATE src)
target_compile_definitions(pernav_studio PRIVATE PERNAV_STUDIO_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
target_link_libraries(pernav_studio
  PRIVATE pernav::demos pernav::raycast pernav::logs pernav::world2d pernav::common
          nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus PkgConfig::HTTPLIB Threads::Threads)
add_library(pernav::studio ALIAS pernav_studio)


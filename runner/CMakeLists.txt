# The runner links everything; its sources (but main.cpp) form a library so
# that tests can drive the machinery directly.
file(GLOB runner_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM runner_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(pernav_runner_core STATIC ${runner_sources})
target_include_directories(pernav_runner_core PUBLIC src)
target_link_libraries(pernav_runner_core PUBLIC
  pernav::common tomlplusplus::tomlplusplus CLI11::CLI11 nlohmann_json::nlohmann_json NLopt::nlopt_cxx)
foreach(module world2d raycast logs learn metrics demos)
  if(TARGET pernav_${module})
    target_link_libraries(pernav_runner_core PUBLIC pernav::${module})
  endif()
endforeach()
add_library(pernav::runner_core ALIAS pernav_runner_core)

add_executable(runner src/main.cpp)
target_link_libraries(runner PRIVATE pernav_runner_core)
# The report stage runs the renderer from the source tree.
target_compile_definitions(pernav_runner_core PRIVATE
  PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PERNAV_VERSION="${PROJECT_VERSION}")

# The Python module against its C++ core: navenv_bench steps runner::NavEnv
# from C++, env_bench.py runs it and then pernav.Env and pernav.VecEnv(2)
# from Python over the same actions, and prints the three side by side.
if(NOT PERNAV_BUILD_PYTHON)
  return()
endif()
add_executable(navenv_bench navenv_bench.cpp)
target_link_libraries(navenv_bench PRIVATE pernav::runner_pipeline)
target_compile_definitions(navenv_bench PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

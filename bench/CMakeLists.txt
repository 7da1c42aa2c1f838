# One sub-folder of benchmarks per module; each owns its CMakeLists.txt.
# Benchmarks print their figures; they are never timed tests.
file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT children)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()

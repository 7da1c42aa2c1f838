# experiments/ holds data (scenes, demonstrations, manifests) and the analysis.
foreach(part metrics analysis demos claims personas)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

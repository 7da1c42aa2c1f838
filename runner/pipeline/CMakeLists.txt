# The navigation pipeline: one file per stage in src/stages/, registered in
# src/table.cpp; it reaches the engine through engine/'s public headers only.
file(GLOB pipeline_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/stages/*.cpp)
# libspng writes the PNG pictures (images.cpp).
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET GLOBAL spng)
add_library(pernav_runner_pipeline STATIC ${pipeline_sources})
target_include_directories(pernav_runner_pipeline PUBLIC include PRIVATE src)
target_link_libraries(pernav_runner_pipeline
  PUBLIC pernav::runner_engine
  PRIVATE NLopt::nlopt_cxx PkgConfig::SPNG)
foreach(module world2d raycast logs learn metrics demos personas claims)
  if(TARGET pernav_${module})
    target_link_libraries(pernav_runner_pipeline PUBLIC pernav::${module})
  endif()
endforeach()
# The report stage runs the renderer from the source tree.
target_compile_definitions(pernav_runner_pipeline PRIVATE
  PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PERNAV_VERSION="${PROJECT_VERSION}")
add_library(pernav::runner_pipeline ALIAS pernav_runner_pipeline)

cmake_minimum_required(VERSION 3.25)
project(pernav VERSION 0.1.0 LANGUAGES C CXX)

# Results must match golden hashes across machines: the default build targets
# x86-64-v3 with contraction off. PERNAV_NATIVE is for local speed experiments
# only; its results do NOT match the committed golden hashes.
option(PERNAV_NATIVE "Build for the host CPU (-march=native); does not match golden hashes" OFF)
option(PERNAV_BUILD_TESTS "Build the tests" ON)
option(PERNAV_BUILD_BENCH "Build the benchmarks" ON)
option(PERNAV_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(PERNAV_BUILD_PYTHON "Build the Python module pernav (python/; needs pybind11-dev, python3-numpy)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
if(PERNAV_NATIVE)
  message(WARNING "PERNAV_NATIVE=ON: results will not match the golden hashes")
  add_compile_options(-march=native)
  add_compile_definitions(PERNAV_NATIVE_BUILD=1)
else()
  add_compile_options(-march=x86-64-v3)
endif()

if(PERNAV_BUILD_PYTHON)
  # The module links the static libraries into a shared object. Without
  # semantic interposition PIC code is compiled as the default PIE code is.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

find_package(Threads REQUIRED)
find_package(box2d 2.4 REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Two installed configs are both named NLopt; the plain lookup finds the C one.
find_package(NLopt 2.7 REQUIRED CONFIG NAMES NLopt
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS arkode nvecserial)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Module folders (DESIGN.md section 2), leaves first so targets exist for
# the modules that use them.
foreach(module common learn logs world2d raycast experiments studio runner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(PERNAV_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(PERNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(PERNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python module `pernav` (python/README.md): the package folder
# build/python/pernav holds __init__.py and the compiled _pernav, built
# against Debian's /usr/bin/python3 whatever python3 comes first on the PATH.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 REQUIRED CONFIG)

# NO_EXTRAS: no LTO, the project's flags only.
pybind11_add_module(_pernav MODULE NO_EXTRAS src/module.cpp src/env_bindings.cpp src/logs_bindings.cpp
  src/policy_bindings.cpp)
target_link_libraries(_pernav PRIVATE pernav::runner_pipeline Python::NumPy Threads::Threads)
target_compile_definitions(_pernav PRIVATE PERNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(_pernav PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/pernav)
configure_file(pernav/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/pernav/__init__.py COPYONLY)
set(PERNAV_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL "the folder to put on PYTHONPATH for `import pernav`")

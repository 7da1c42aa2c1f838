// The parts of the module _pernav, one function per C++ library bound.
#pragma once

#include <pybind11/pybind11.h>

namespace pernav_py {

void bind_env(pybind11::module_& m);
void bind_logs(pybind11::module_& m);
void bind_policy(pybind11::module_& m);

}  // namespace pernav_py

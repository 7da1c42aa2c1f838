// _pernav: the C++ core of the Python package pernav (python/pernav/__init__.py
// adds the spaces and the Gymnasium class). C++ errors become Python ones:
// a file that is not there FileNotFoundError, bad settings ValueError.
#include <filesystem>

#include "bindings.h"
#include "demos/demos.h"
#include "pipeline/env.h"
#include "world2d/scene.h"

namespace py = pybind11;

PYBIND11_MODULE(_pernav, m) {
  m.doc() = "pernav's environment, bound from C++ (world2d, raycast and the runner's eval episodes)";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const runner::EnvFileMissing& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const world2d::SceneError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const demos::DemonstrationError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.attr("SOURCE_DIR") = PERNAV_SOURCE_DIR;
  pernav_py::bind_env(m);
  pernav_py::bind_logs(m);
  pernav_py::bind_policy(m);
}

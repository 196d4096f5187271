// _coni: the C++ half of the Python package coni (python/coni/__init__.py is the other).
#include "bindings.hpp"

PYBIND11_MODULE(_coni, m) {
  m.doc() = "coni's libraries for Python: the C++ half of the package coni (import coni, not _coni).";
  coni::python::registerErrors(m);
  coni::python::registerReference(m);
  coni::python::registerFlight(m);
  coni::python::registerOnboard(m);
  coni::python::registerSweep(m);
}

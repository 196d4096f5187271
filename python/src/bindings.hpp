#pragma once
// The module's areas, each registering its part of _coni (module.cpp calls them in order).
#include <pybind11/pybind11.h>

namespace coni::python {

void registerErrors(pybind11::module_& m);     // errors.cpp: InputError, the translation of C++ exceptions
void registerReference(pybind11::module_& m);  // reference.cpp: Reference, author, read_reference, check
void registerFlight(pybind11::module_& m);     // flight.cpp: fly, Flight's C++ half, read_log
void registerOnboard(pybind11::module_& m);    // onboard.cpp: OnboardController
void registerSweep(pybind11::module_& m);      // sweep.cpp: sweep, read_sweep

}  // namespace coni::python

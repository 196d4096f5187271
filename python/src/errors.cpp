#include <exception>
#include <stdexcept>

#include "bindings.hpp"
#include "coni/common/error.hpp"

namespace coni::python {

void registerErrors(pybind11::module_& m) {
  // A user's error (InputError, the CLI's exit 2) keeps its one-line message and is a
  // ValueError; every other C++ exception is a bug (the CLI's exit 3): RuntimeError, never
  // pybind11's mapping of invalid_argument to ValueError, which would pass for the user's.
  static pybind11::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  input_error.doc() = "A user's error (a file, a field, a value, an option): its message is coni's one line naming them.";
  pybind11::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const pybind11::error_already_set&) {
      throw;  // a Python exception on its way back out
    } catch (const pybind11::builtin_exception&) {
      throw;  // the binding's own (pybind11 maps them)
    } catch (const InputError& error) {
      input_error(escapeControl(error.what()).c_str());  // one line, as the CLI prints it
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "out of memory");
    } catch (const std::exception& error) {
      PyErr_SetString(PyExc_RuntimeError, (std::string("internal error: ") + error.what()).c_str());
    }
  });
}

}  // namespace coni::python

// Errors: std::invalid_argument → ValueError (pybind11's default); d2f::Error → d2f.Error.
#include <d2f/core/error.hpp>

#include "bindings.hpp"

namespace py = pybind11;

namespace d2f::bindings {

void bind_core(py::module_& m) {
  py::register_exception<d2f::Error>(m, "Error", PyExc_RuntimeError);
  m.attr("__version__") = D2F_VERSION;
}

}  // namespace d2f::bindings

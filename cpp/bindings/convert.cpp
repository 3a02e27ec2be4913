// check_real_array: the dtype and ndim check every array argument passes (convert.hpp).
#include "convert.hpp"

#include <string>

namespace py = pybind11;

namespace d2f::bindings {

void check_real_array(py::handle obj, int min_ndim, int max_ndim, const char* name, ArrayKind kind) {
  const std::string what = name != nullptr ? std::string(name) : std::string("an array argument");
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    // A list or tuple: numpy infers its dtype (strings stay strings, mixed objects become objects).
    try {
      a = py::array::ensure(obj);
    } catch (const py::error_already_set&) {
      a = py::array();
    }
    if (!a) {
      PyErr_Clear();
      throw py::value_error("expected " + what + " as an array of numbers, got " +
                            std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
    }
  }
  const char k = a.dtype().kind();
  const bool ok = k == 'b' || k == 'i' || k == 'u' || (k == 'f' && kind == ArrayKind::kNumber);
  if (!ok) {
    throw py::value_error("expected " + what + " with a " + (kind == ArrayKind::kMask ? "bool or integer" : "real (bool, integer or float)") +
                          " dtype, got " + std::string(py::str(a.dtype())));
  }
  const int ndim = static_cast<int>(a.ndim());
  if (ndim < min_ndim || ndim > max_ndim) {
    const std::string expected = min_ndim == max_ndim ? std::to_string(min_ndim)
                                                      : std::to_string(min_ndim) + " to " + std::to_string(max_ndim);
    throw py::value_error("expected " + what + " with " + expected + " dimension" + (max_ndim == 1 ? "" : "s") + ", got " +
                          std::to_string(ndim));
  }
}

}  // namespace d2f::bindings

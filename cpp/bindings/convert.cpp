// check_real_array: the dtype and ndim check every array argument passes (convert.hpp).
#include "convert.hpp"

#include <limits>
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

int int_from(py::handle obj, const char* name) {
  if (PyBool_Check(obj.ptr()) || !PyIndex_Check(obj.ptr())) {
    throw py::value_error(std::string("expected ") + name + " as an integer, got " +
                          std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  }
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(obj.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0 || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw py::value_error(std::string("expected ") + name + " within int's range, got " + std::string(py::str(i)));
  }
  return static_cast<int>(v);
}

void throw_shape_mismatch(py::handle obj, int rows, int cols) {
  const py::array a = py::array::ensure(obj);
  std::string got = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
  got += a.ndim() == 1 ? ",)" : ")";
  auto dim = [](int n, const char* any) { return n == Eigen::Dynamic ? std::string(any) : std::to_string(n); };
  const std::string expected = cols == 1 ? "(" + dim(rows, "N") + ",)" : "(" + dim(rows, "N") + ", " + dim(cols, "M") + ")";
  throw py::value_error("expected an array of shape " + expected + ", got shape " + got);
}

}  // namespace d2f::bindings

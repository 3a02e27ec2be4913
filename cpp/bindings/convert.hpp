#pragma once
// The one conversion helper at the binding boundary (docs/style.rst 11): every array argument is checked
// by `check_real_array` before pybind11 converts it. Without it numpy casts silently: complex arrays
// lose their imaginary part, strings parse as numbers, object arrays are unpacked.
//
// Eigen::Ref arguments get it through the type casters below (explicit specialisations for the Ref
// types the bindings use, which check and then delegate to pybind11's caster of an equivalent Ref);
// plain Eigen arguments are taken as these Refs in the bindings, and numpy array arguments call
// `check_real_array` (through `real_array`) themselves. Included before any binding code.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include <d2f/cloud/points.hpp>

#include <Eigen/Core>
#include <memory>

namespace d2f::bindings {

/// Which dtypes an argument accepts: numbers (bool, integer, float) or masks (bool, integer).
enum class ArrayKind { kNumber, kMask };

/// Throws ValueError unless `obj` is an array or array-like (list, tuple) whose numpy dtype is bool,
/// integer or floating (not complex, string, bytes, object, datetime or structured; for kMask not
/// floating either) and whose ndim lies in [min_ndim, max_ndim]. `name` (may be null) is quoted.
void check_real_array(pybind11::handle obj, int min_ndim, int max_ndim, const char* name = nullptr,
                      ArrayKind kind = ArrayKind::kNumber);

/// `obj` as an int: ValueError (not pybind11's TypeError) for a bool, a non-integer, or a value
/// outside int's range.
int int_from(pybind11::handle obj, const char* name);

/// Throws ValueError: `obj` (a real array) does not have the shape `rows`×`cols` (Eigen::Dynamic: any)
/// that the argument needs.
[[noreturn]] void throw_shape_mismatch(pybind11::handle obj, int rows, int cols);

/// `obj` checked by check_real_array, then as a C-contiguous array of T (a copy only if needed).
template <typename T>
pybind11::array_t<T, pybind11::array::c_style | pybind11::array::forcecast> real_array(
    pybind11::handle obj, int min_ndim, int max_ndim, const char* name,
    ArrayKind kind = std::is_same_v<T, bool> ? ArrayKind::kMask : ArrayKind::kNumber) {
  check_real_array(obj, min_ndim, max_ndim, name, kind);
  return pybind11::array_t<T, pybind11::array::c_style | pybind11::array::forcecast>::ensure(obj);
}

}  // namespace d2f::bindings

namespace pybind11::detail {

// Checks the argument, then loads it as `Equivalent` (the same Ref with its stride spelled out, a
// distinct type with pybind11's own caster) and exposes it as `Type` without a copy.
template <typename Type, typename Equivalent, int MinNdim, int MaxNdim>
struct d2f_checked_ref_caster {
  using Inner = type_caster<Equivalent>;
  static constexpr auto name = Inner::name;

  bool load(handle src, bool convert) {
    if (!convert && !isinstance<array>(src)) return false;
    ::d2f::bindings::check_real_array(src, MinNdim, MaxNdim);
    if (!inner_.load(src, convert)) {
      if (!convert) return false;  // pybind11 retries with conversion
      ::d2f::bindings::throw_shape_mismatch(src, Type::RowsAtCompileTime, Type::ColsAtCompileTime);
    }
    const Equivalent& e = inner_;
    ref_ = std::make_unique<Type>(e);
    return true;
  }

  template <typename T>
  using cast_op_type = pybind11::detail::cast_op_type<T>;
  operator Type*() { return ref_.get(); }
  operator Type&() { return *ref_; }

 private:
  Inner inner_;
  std::unique_ptr<Type> ref_;
};

template <>
struct type_caster<Eigen::Ref<const Eigen::VectorXd>>
    : d2f_checked_ref_caster<Eigen::Ref<const Eigen::VectorXd>, Eigen::Ref<const Eigen::VectorXd, 0, Eigen::Stride<0, 1>>, 1, 1> {};

template <>
struct type_caster<Eigen::Ref<const Eigen::MatrixXd>>
    : d2f_checked_ref_caster<Eigen::Ref<const Eigen::MatrixXd>,
                             Eigen::Ref<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, 0>>, 1, 2> {};

template <>
struct type_caster<Eigen::Ref<const ::d2f::cloud::Points>>
    : d2f_checked_ref_caster<Eigen::Ref<const ::d2f::cloud::Points>,
                             Eigen::Ref<const ::d2f::cloud::Points, 0, Eigen::Stride<Eigen::Dynamic, 0>>, 2, 2> {};

}  // namespace pybind11::detail

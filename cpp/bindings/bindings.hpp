#pragma once
// Declarations of the per-area binding functions that module.cpp assembles.
#include <pybind11/pybind11.h>

namespace d2f::bindings {
void bind_core(pybind11::module_& m);
void bind_kin(pybind11::module_& m);
}  // namespace d2f::bindings

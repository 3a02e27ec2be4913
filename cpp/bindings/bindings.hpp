#pragma once
// Declarations of the per-area binding functions that module.cpp assembles.
#include <pybind11/pybind11.h>

#include <d2f/kin/robot_model.hpp>
#include <pybind11/numpy.h>

#include <vector>

namespace d2f::bindings {
/// (K, 4, 4) float array → K poses, with a ValueError naming `name` for any other shape.
std::vector<kin::Pose> poses_from_array(const pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>& a,
                                        const char* name);
/// K poses → a (K, 4, 4) float64 array.
pybind11::array_t<double> poses_to_array(const std::vector<kin::Pose>& poses);

void bind_core(pybind11::module_& m);
void bind_kin(pybind11::module_& m);
void bind_spline(pybind11::module_& m);
void bind_traj(pybind11::module_& m);
void bind_control(pybind11::module_& m);
void bind_cloud(pybind11::module_& m);
void bind_sim(pybind11::module_& m);
}  // namespace d2f::bindings

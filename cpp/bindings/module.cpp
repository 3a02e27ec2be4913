// The module file only assembles (docs/style.rst 2).
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "d2f C++ engine (private; use the d2f package).";
  d2f::bindings::bind_core(m);
  d2f::bindings::bind_kin(m);
  d2f::bindings::bind_spline(m);
  d2f::bindings::bind_traj(m);
  d2f::bindings::bind_control(m);
  d2f::bindings::bind_cloud(m);
  d2f::bindings::bind_sim(m);
  d2f::bindings::bind_rl(m);
}

// Bindings of the C controller face (conversions only): lets Python check that a controller reading a
// plan file follows exactly what the planner sampled.
#include <d2f/control.h>

#include <pybind11/eigen.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "bindings.hpp"

namespace py = pybind11;

namespace d2f::bindings {
namespace {

struct TrajectoryDeleter {
  void operator()(d2f_trajectory* t) const { d2f_trajectory_free(t); }
};

// A loaded controller trajectory, owned.
struct ControllerTrajectory {
  std::unique_ptr<d2f_trajectory, TrajectoryDeleter> handle;
};

}  // namespace

void bind_control(py::module_& m) {
  py::class_<ControllerTrajectory>(m, "ControllerTrajectory",
                                   "A trajectory file as the C controller API (d2f/control.h) reads and samples it.")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            d2f_error err{};
            d2f_trajectory* t = d2f_trajectory_load(path.string().c_str(), &err);
            if (t == nullptr) throw std::invalid_argument(err.message);
            return ControllerTrajectory{std::unique_ptr<d2f_trajectory, TrajectoryDeleter>(t)};
          },
          py::arg("path"))
      .def_property_readonly("duration", [](const ControllerTrajectory& c) { return d2f_trajectory_duration(c.handle.get()); })
      .def_property_readonly("dof", [](const ControllerTrajectory& c) { return d2f_trajectory_dof(c.handle.get()); })
      .def(
          "sample",
          [](const ControllerTrajectory& c, const Eigen::Ref<const Eigen::VectorXd>& times) {
            const Eigen::Index n = times.size(), d = static_cast<Eigen::Index>(d2f_trajectory_dof(c.handle.get()));
            Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> q(n, d), qd(n, d), qdd(n, d);
            for (Eigen::Index i = 0; i < n; ++i) {
              const d2f_status s = d2f_trajectory_sample(c.handle.get(), times[i], q.row(i).data(), qd.row(i).data(),
                                                         qdd.row(i).data());
              if (s < 0) throw std::invalid_argument(std::string("sampling failed: ") + d2f_status_name(s));
            }
            return py::make_tuple(q, qd, qdd);
          },
          py::arg("times"), "(q, qd, qdd) at the given times, through d2f_trajectory_sample.");
}

}  // namespace d2f::bindings

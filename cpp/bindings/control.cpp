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

  py::class_<d2f_cartesian_impedance>(m, "CartesianImpedance",
                                      "Gains of the C controller's Cartesian impedance law (d2f/control.h, "
                                      "d2f_cartesian_impedance): K and D diagonal in a task frame, a force and a moment limit, "
                                      "a null-space posture term, joint torque limits.")
      .def(py::init([](const Eigen::Matrix3d& frame, const Eigen::Matrix<double, 6, 1>& stiffness,
                       const Eigen::Matrix<double, 6, 1>& damping, double force_limit, double moment_limit,
                       double nullspace_stiffness, double nullspace_damping, const Eigen::VectorXd& torque_limit) {
             d2f_cartesian_impedance g{};
             if (torque_limit.size() < 1 || torque_limit.size() > D2F_MAX_DOF)
               throw std::invalid_argument("torque_limit needs 1 to " + std::to_string(D2F_MAX_DOF) + " joints, got " +
                                           std::to_string(torque_limit.size()));
             g.dof = static_cast<size_t>(torque_limit.size());
             for (int r = 0; r < 3; ++r)
               for (int c = 0; c < 3; ++c) g.frame[3 * r + c] = frame(r, c);
             for (int i = 0; i < 6; ++i) {
               g.stiffness[i] = stiffness[i];
               g.damping[i] = damping[i];
             }
             g.force_limit = force_limit;
             g.moment_limit = moment_limit;
             g.nullspace_stiffness = nullspace_stiffness;
             g.nullspace_damping = nullspace_damping;
             for (Eigen::Index j = 0; j < torque_limit.size(); ++j) g.torque_limit[j] = torque_limit[j];
             d2f_error why{};
             if (d2f_cartesian_impedance_check(&g, &why) != D2F_OK) throw std::invalid_argument(why.message);
             return g;
           }),
           py::arg("frame"), py::arg("stiffness"), py::arg("damping"), py::arg("force_limit"), py::arg("moment_limit"),
           py::arg("nullspace_stiffness"), py::arg("nullspace_damping"), py::arg("torque_limit"))
      .def_property_readonly("dof", [](const d2f_cartesian_impedance& g) { return g.dof; })
      .def_property_readonly("force_limit", [](const d2f_cartesian_impedance& g) { return g.force_limit; })
      .def(
          "torque",
          [](const d2f_cartesian_impedance& g, const Eigen::Ref<const Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>& J,
             const Eigen::Matrix<double, 6, 1>& e, const Eigen::Matrix<double, 6, 1>& de, const Eigen::VectorXd& q,
             const Eigen::VectorXd& qd, const Eigen::VectorXd& q_null) {
            const Eigen::Index n = static_cast<Eigen::Index>(g.dof);
            if (J.cols() != n || q.size() != n || qd.size() != n || q_null.size() != n)
              throw std::invalid_argument("expected a (6, " + std::to_string(n) + ") Jacobian and q, qd, q_null of " +
                                          std::to_string(n));
            Eigen::VectorXd tau(n);
            const d2f_status s = d2f_cartesian_impedance_torque(&g, J.data(), e.data(), de.data(), q.data(), qd.data(),
                                                                q_null.data(), tau.data());
            if (s < 0) throw std::invalid_argument(std::string("Cartesian impedance failed: ") + d2f_status_name(s));
            return py::make_tuple(tau, s == D2F_CLAMPED);
          },
          py::arg("jacobian"), py::arg("pose_error"), py::arg("twist_error"), py::arg("q"), py::arg("qd"), py::arg("q_null"),
          "(tau, clamped) through d2f_cartesian_impedance_torque.");
}

}  // namespace d2f::bindings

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

  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Mat4R = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
  auto traj = py::reinterpret_borrow<py::class_<ControllerTrajectory>>(m.attr("ControllerTrajectory"));
  traj.def_static(
          "from_arrays",
          [](const Eigen::VectorXd& times, const Eigen::Ref<const RowMajor>& positions, const Eigen::VectorXd& lower,
             const Eigen::VectorXd& upper) {
            const auto n = static_cast<std::size_t>(positions.cols());
            if (positions.rows() != times.size() || lower.size() != positions.cols() || upper.size() != positions.cols())
              throw std::invalid_argument("expected times (K), positions (K, N), lower and upper (N)");
            const RowMajor q = positions;
            d2f_error err{};
            d2f_trajectory* t = d2f_trajectory_from_arrays(static_cast<std::size_t>(times.size()), n, times.data(), q.data(),
                                                           lower.data(), upper.data(), &err);
            if (t == nullptr) throw std::invalid_argument(err.message);
            return ControllerTrajectory{std::unique_ptr<d2f_trajectory, TrajectoryDeleter>(t)};
          },
          py::arg("times"), py::arg("positions"), py::arg("lower"), py::arg("upper"),
          "Through d2f_trajectory_from_arrays (±inf limits: none).")
      .def(
          "with_pull",
          [](const ControllerTrajectory& c, const std::string& kind, const Eigen::Vector3d& axis, const Eigen::Vector3d& origin,
             const Mat4R& grasp, double q_start, double q_goal, double lead, const d2f_cartesian_impedance& gains) {
            d2f_pull p{};
            if (kind == "revolute") {
              p.kind = D2F_JOINT_REVOLUTE;
            } else if (kind == "prismatic") {
              p.kind = D2F_JOINT_PRISMATIC;
            } else {
              throw std::invalid_argument("pull kind must be 'revolute' or 'prismatic', got '" + kind + "'");
            }
            for (int i = 0; i < 3; ++i) {
              p.axis[i] = axis[i];
              p.origin[i] = origin[i];
            }
            for (int i = 0; i < 16; ++i) p.grasp[i] = grasp.data()[i];
            p.q_start = q_start;
            p.q_goal = q_goal;
            p.lead = lead;
            p.gains = gains;
            d2f_error err{};
            d2f_trajectory* t = d2f_trajectory_with_pull(c.handle.get(), &p, &err);
            if (t == nullptr) throw std::invalid_argument(err.message);
            return ControllerTrajectory{std::unique_ptr<d2f_trajectory, TrajectoryDeleter>(t)};
          },
          py::arg("kind"), py::arg("axis"), py::arg("origin"), py::arg("grasp"), py::arg("q_start"), py::arg("q_goal"),
          py::arg("lead"), py::arg("gains"), "A copy carrying a d2f_pull (d2f_trajectory_with_pull; gains.frame is unused).")
      .def(
          "save",
          [](const ControllerTrajectory& c, const std::filesystem::path& path) {
            d2f_error err{};
            if (d2f_trajectory_save(c.handle.get(), path.string().c_str(), &err) != D2F_OK) throw std::invalid_argument(err.message);
          },
          py::arg("path"), "Through d2f_trajectory_save (atomic; version 2 when it carries a pull).")
      .def_property_readonly(
          "pull",
          [](const ControllerTrajectory& c) -> py::object {
            d2f_pull p{};
            if (d2f_trajectory_pull(c.handle.get(), &p) != D2F_OK) return py::none();
            py::dict d;
            d["kind"] = p.kind == D2F_JOINT_REVOLUTE ? "revolute" : "prismatic";
            d["axis"] = Eigen::Vector3d(p.axis[0], p.axis[1], p.axis[2]);
            d["origin"] = Eigen::Vector3d(p.origin[0], p.origin[1], p.origin[2]);
            d["grasp"] = Mat4R(Eigen::Map<const Mat4R>(p.grasp));
            d["q_start"] = p.q_start;
            d["q_goal"] = p.q_goal;
            d["lead"] = p.lead;
            d["stiffness"] = Eigen::Matrix<double, 6, 1>(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(p.gains.stiffness));
            d["damping"] = Eigen::Matrix<double, 6, 1>(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(p.gains.damping));
            d["force_limit"] = p.gains.force_limit;
            d["moment_limit"] = p.gains.moment_limit;
            d["nullspace_stiffness"] = p.gains.nullspace_stiffness;
            d["nullspace_damping"] = p.gains.nullspace_damping;
            d["torque_limit"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(p.gains.torque_limit, static_cast<Eigen::Index>(p.gains.dof)));
            return std::move(d);
          },
          "The d2f_pull the file carries, as a dict (None: a version-1 file, no pull).")
      .def(
          "pull_reference",
          [](const ControllerTrajectory& c, double opening) {
            d2f_pull p{};
            if (d2f_trajectory_pull(c.handle.get(), &p) != D2F_OK) throw std::invalid_argument("this trajectory carries no pull");
            Mat4R T;
            Eigen::Matrix<double, 3, 3, Eigen::RowMajor> F;
            const d2f_status s = d2f_pull_reference(&p, opening, T.data(), F.data());
            if (s < 0) throw std::invalid_argument(std::string("pull reference failed: ") + d2f_status_name(s));
            return py::make_tuple(T, F, s == D2F_CLAMPED);
          },
          py::arg("opening"), "(TCP pose (4, 4), task frame (3, 3), clamped) through d2f_pull_reference.")
      .def(
          "pull_opening",
          [](const ControllerTrajectory& c, const Eigen::Vector3d& tcp_position) {
            d2f_pull p{};
            if (d2f_trajectory_pull(c.handle.get(), &p) != D2F_OK) throw std::invalid_argument("this trajectory carries no pull");
            double q = 0.0;
            const d2f_status s = d2f_pull_opening(&p, tcp_position.data(), &q);
            if (s < 0) throw std::invalid_argument(std::string("pull opening failed: ") + d2f_status_name(s));
            return q;
          },
          py::arg("tcp_position"), "The part's opening measured from the TCP position, through d2f_pull_opening.");
}

}  // namespace d2f::bindings

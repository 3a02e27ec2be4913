// Bindings of d2f::traj (conversions only). Options are plain attribute bags: the Python layer
// (d2f.plan) sets them from keywords whose names are the C++ field names.
#include <d2f/traj/joint_plan.hpp>
#include <d2f/traj/rigid_grasp.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>

#include "bindings.hpp"

namespace py = pybind11;

namespace d2f::bindings {

void bind_traj(py::module_& m) {
  using namespace d2f::traj;

  py::enum_<Algorithm>(m, "Algorithm", "The solvers: gradient-based local NLopt algorithms, and lm (structured Levenberg-Marquardt).")
      .value("lbfgs", Algorithm::kLbfgs)
      .value("slsqp", Algorithm::kSlsqp)
      .value("mma", Algorithm::kMma)
      .value("truncated_newton", Algorithm::kTruncatedNewton)
      .value("variable_metric", Algorithm::kVariableMetric)
      .value("lm", Algorithm::kLevenbergMarquardt);
  py::enum_<Initialisation>(m, "Initialisation")
      .value("rigid_ik", Initialisation::kRigidIk, "Kabsch fit per step, then IK seeded by the step before")
      .value("hold", Initialisation::kHold, "every q_t = q_0");
  py::enum_<ManipulabilityKind>(m, "ManipulabilityKind")
      .value("translational", ManipulabilityKind::kTranslational)
      .value("full", ManipulabilityKind::kFull);
  py::enum_<RigidGraspStatus>(m, "RigidGraspStatus")
      .value("converged", RigidGraspStatus::kConverged)
      .value("iteration_limit", RigidGraspStatus::kIterationLimit)
      .value("failed", RigidGraspStatus::kFailed)
      .value("invalid_input", RigidGraspStatus::kInvalidInput);

  py::class_<RigidGraspOptions>(m, "RigidGraspOptions", "Settings of optimize_rigid_grasp; defaults are the paper's.")
      .def(py::init<>())
      .def_readwrite("w_f", &RigidGraspOptions::w_f, "flow-following weight (paper: 10)")
      .def_readwrite("w_r", &RigidGraspOptions::w_r, "reachability weight (paper: 100)")
      .def_readwrite("w_s", &RigidGraspOptions::w_s, "pose-smoothness weight (paper: 1)")
      .def_readwrite("w_m", &RigidGraspOptions::w_m, "manipulability weight (paper: 0.01)")
      .def_readwrite("rotation_weight", &RigidGraspOptions::rotation_weight, "rho: weight of theta^2 in C_s")
      .def_readwrite("joint_limit_margin", &RigidGraspOptions::joint_limit_margin, "[rad]")
      .def_property(
          "workspace_lower", [](const RigidGraspOptions& o) { return o.workspace_lower; },
          [](RigidGraspOptions& o, const py::object& v) { o.workspace_lower = vector_from(v, 3, "workspace_lower"); }, "(3) [m]")
      .def_property(
          "workspace_upper", [](const RigidGraspOptions& o) { return o.workspace_upper; },
          [](RigidGraspOptions& o, const py::object& v) { o.workspace_upper = vector_from(v, 3, "workspace_upper"); }, "(3) [m]")
      .def_readwrite("manipulability", &RigidGraspOptions::manipulability)
      .def_readwrite("manipulability_epsilon", &RigidGraspOptions::manipulability_epsilon)
      .def_readwrite("hard_joint_limits", &RigidGraspOptions::hard_joint_limits)
      .def_readwrite("algorithm", &RigidGraspOptions::algorithm)
      .def_readwrite("initialisation", &RigidGraspOptions::initialisation)
      .def_readwrite("max_evaluations", &RigidGraspOptions::max_evaluations)
      .def_readwrite("lbfgs_memory", &RigidGraspOptions::lbfgs_memory, "L-BFGS corrections stored")
      .def_readwrite("ftol_rel", &RigidGraspOptions::ftol_rel)
      .def_readwrite("xtol_rel", &RigidGraspOptions::xtol_rel)
      .def_readwrite("max_time", &RigidGraspOptions::max_time, "[s], 0 = none")
      .def_readwrite("lm_initial_damping", &RigidGraspOptions::lm_initial_damping,
                     "lm: damping of the first step, relative to diag(J^T J)");

  py::class_<CostTerms>(m, "CostTerms", "Weighted cost terms, summed over steps.")
      .def_readonly("flow", &CostTerms::flow)
      .def_readonly("reachability", &CostTerms::reachability)
      .def_readonly("smoothness", &CostTerms::smoothness)
      .def_readonly("manipulability", &CostTerms::manipulability)
      .def_property_readonly("total", &CostTerms::total);

  py::class_<RigidGraspResult>(m, "RigidGraspResult")
      .def_readonly("status", &RigidGraspResult::status)
      .def_readonly("message", &RigidGraspResult::message)
      .def_readonly("q", &RigidGraspResult::q, "(H, N) optimised q_1..q_H")
      .def_property_readonly("tcp_poses", [](const RigidGraspResult& r) { return poses_to_array(r.tcp_poses); },
                             "(H, 4, 4)")
      .def_readonly("iterations", &RigidGraspResult::iterations, "objective evaluations")
      .def_readonly("initial_cost", &RigidGraspResult::initial_cost)
      .def_readonly("cost", &RigidGraspResult::cost)
      .def_readonly("mean_point_error", &RigidGraspResult::mean_point_error, "(H) [m], NaN where none visible")
      .def_readonly("solve_time", &RigidGraspResult::solve_time, "[s]")
      .def_property_readonly("success", &RigidGraspResult::success);

  m.def(
      "optimize_rigid_grasp",
      [](const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
         const Eigen::Ref<const PointRows>& points_tcp, const py::object& target_in, const py::object& visible_in,
         const RigidGraspOptions& options) {
        const auto target = real_array<double>(target_in, 3, 3, "target");
        const auto visible = real_array<bool>(visible_in, 2, 2, "visible");
        if (target.shape(2) != 3) {
          throw std::invalid_argument("expected target of shape (H, n, 3), got last dimension " + std::to_string(target.shape(2)));
        }
        const Eigen::Map<const PointRows> tg(target.data(), target.shape(0) * target.shape(1), 3);
        const Eigen::Map<const VisibleMask> vis(visible.data(), visible.shape(0), visible.shape(1));
        if (target.shape(0) != visible.shape(0) || target.shape(1) != visible.shape(1)) {
          throw std::invalid_argument("target is (" + std::to_string(target.shape(0)) + ", " +
                                      std::to_string(target.shape(1)) + ", 3) but visible is (" +
                                      std::to_string(visible.shape(0)) + ", " + std::to_string(visible.shape(1)) + ")");
        }
        py::gil_scoped_release release;
        return optimize_rigid_grasp(robot, q0, points_tcp, tg, vis, options);
      },
      py::arg("robot"), py::arg("q0"), py::arg("points_tcp"), py::arg("target"), py::arg("visible"),
      py::arg_v("options", RigidGraspOptions{}, "RigidGraspOptions()"),
      "Optimise q_1..q_H so grasped points (n, 3) in the TCP frame follow target (H, n, 3) where visible (H, n).");

  py::class_<RigidGraspObjective>(m, "RigidGraspObjective",
                                  "The flow-tracking cost alone, for tests and for other solvers: cost and gradient, "
                                  "and the same cost as least-squares residuals with their Jacobian.")
      .def(py::init([](const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0,
                       const Eigen::Ref<const PointRows>& points_tcp, const py::object& target_in,
                       const py::object& visible_in, const RigidGraspOptions& options) {
             const auto target = real_array<double>(target_in, 3, 3, "target");
             const auto visible = real_array<bool>(visible_in, 2, 2, "visible");
             if (target.shape(2) != 3 || target.shape(0) != visible.shape(0) || target.shape(1) != visible.shape(1)) {
               throw std::invalid_argument("expected target (H, n, 3) and visible (H, n) of the same H and n");
             }
             const Eigen::Map<const PointRows> tg(target.data(), target.shape(0) * target.shape(1), 3);
             const Eigen::Map<const VisibleMask> vis(visible.data(), visible.shape(0), visible.shape(1));
             return RigidGraspObjective(robot, q0, points_tcp, tg, vis, options);
           }),
           py::arg("robot"), py::arg("q0"), py::arg("points_tcp"), py::arg("target"), py::arg("visible"),
           py::arg_v("options", RigidGraspOptions{}, "RigidGraspOptions()"))
      .def_property_readonly("steps", &RigidGraspObjective::steps, "H")
      .def_property_readonly("dof", &RigidGraspObjective::dof, "N")
      .def_property_readonly("variables", &RigidGraspObjective::variables, "H*N")
      .def_property_readonly("residual_count", &RigidGraspObjective::residual_count, "M")
      .def(
          "evaluate",
          [](RigidGraspObjective& o, const Eigen::Ref<const Eigen::VectorXd>& x) {
            if (x.size() != o.variables()) throw std::invalid_argument("x must have H*N entries");
            Eigen::VectorXd g(o.variables());
            const double f = o.evaluate(x.data(), g.data());
            return py::make_tuple(f, g);
          },
          py::arg("x"), "(cost, gradient (H*N)) at x = [q_1; ...; q_H].")
      .def(
          "residuals",
          [](RigidGraspObjective& o, const Eigen::Ref<const Eigen::VectorXd>& x, bool jacobian) -> py::object {
            if (x.size() != o.variables()) throw std::invalid_argument("x must have H*N entries");
            Eigen::VectorXd r;
            if (!jacobian) {
              o.residuals(x.data(), r);
              return py::cast(r);
            }
            Eigen::MatrixXd j;
            o.residuals(x.data(), r, &j);
            return py::make_tuple(r, j);
          },
          py::arg("x"), py::arg("jacobian") = false,
          "Residuals r (M) with |r|^2 = cost, and with jacobian=True also dr/dx (M, H*N).")
      .def("initial_guess", &RigidGraspObjective::initial_guess, "(H*N) the options' initialisation");

  py::enum_<JointPlanStatus>(m, "JointPlanStatus")
      .value("ok", JointPlanStatus::kOk)
      .value("ik_failed", JointPlanStatus::kIkFailed)
      .value("invalid_input", JointPlanStatus::kInvalidInput);

  py::class_<JointPlanOptions>(m, "JointPlanOptions", "Settings of make_joint_plan.")
      .def(py::init<>())
      .def_readwrite("resample", &JointPlanOptions::resample)
      .def_property(
          "acceleration_limits", [](const JointPlanOptions& o) { return o.acceleration_limits; },
          [](JointPlanOptions& o, const py::object& v) {
            const auto a = real_array<double>(v, 1, 1, "acceleration_limits");
            o.acceleration_limits = Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
          },
          "(N) [rad/s^2]")
      .def_readwrite("velocity_scale", &JointPlanOptions::velocity_scale)
      .def_readwrite("acceleration_scale", &JointPlanOptions::acceleration_scale)
      .def_readwrite("ik", &JointPlanOptions::ik)
      .def_readwrite("max_joint_step", &JointPlanOptions::max_joint_step, "[rad]");

  py::class_<JointPlan>(m, "JointPlan")
      .def_readonly("status", &JointPlan::status)
      .def_readonly("message", &JointPlan::message)
      .def_property_readonly("tcp_poses", [](const JointPlan& p) { return poses_to_array(p.tcp_poses); }, "(K, 4, 4)")
      .def_readonly("waypoints", &JointPlan::waypoints, "(K, N)")
      .def_readonly("ik_position_error", &JointPlan::ik_position_error, "(K) [m]")
      .def_readonly("ik_orientation_error", &JointPlan::ik_orientation_error, "(K) [rad]")
      .def_readonly("trajectory", &JointPlan::trajectory)
      .def_property_readonly("success", &JointPlan::success);

  m.def(
      "make_joint_plan",
      [](const kin::RobotModel& robot, const Eigen::Ref<const Eigen::VectorXd>& q0, const py::object& tcp_poses,
         const JointPlanOptions& options, const Eigen::Ref<const Eigen::MatrixXd>& path) {
        const auto poses = poses_from_array(tcp_poses, "tcp_poses");
        py::gil_scoped_release release;
        return make_joint_plan(robot, q0, poses, options, path);
      },
      py::arg("robot"), py::arg("q0"), py::arg("tcp_poses"), py::arg("options"), py::arg("path") = Eigen::MatrixXd(),
      "Spline + 1 cm / 20 deg resampling of the TCP poses from fk(q0), IK chain, timing within limits.");
}

}  // namespace d2f::bindings

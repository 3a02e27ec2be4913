// Bindings of d2f::cloud (conversions only). Batch cloud work releases the GIL.
#include <d2f/cloud/grasp.hpp>
#include <d2f/cloud/plane.hpp>
#include <d2f/cloud/points.hpp>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace py = pybind11;

namespace d2f::bindings {

void bind_cloud(py::module_& m) {
  using cloud::Points;
  using PointsRef = Eigen::Ref<const Points>;

  m.def("voxel_downsample",
        [](const PointsRef& points, double voxel, std::uint64_t seed) {
          py::gil_scoped_release release;
          return cloud::voxel_downsample(points, voxel, seed);
        },
        py::arg("points"), py::arg("voxel"), py::arg("seed") = 0,
        "Indices of one random point per occupied cube of side voxel [m] (paper: 1.5 cm), ascending.");
  m.def("crop_box",
        [](const PointsRef& points, const py::object& lower, const py::object& upper) {
          return cloud::crop_box(points, vector_from(lower, 3, "lower"), vector_from(upper, 3, "upper"));
        },
        py::arg("points"), py::arg("lower"), py::arg("upper"), "Indices of the points inside the box [lower, upper].");
  m.def("knn",
        [](const PointsRef& points, const PointsRef& queries, int k) {
          Eigen::MatrixXi idx;
          Eigen::MatrixXd dist;
          {
            py::gil_scoped_release release;
            cloud::knn(points, queries, k, idx, dist);
          }
          return py::make_tuple(idx, dist);
        },
        py::arg("points"), py::arg("queries"), py::arg("k"), "(indices, distances), each (Q, k), nearest first.");
  m.def("remove_outliers", &cloud::remove_outliers, py::arg("points"), py::arg("k") = 20, py::arg("std_ratio") = 2.0,
        py::call_guard<py::gil_scoped_release>(), "Indices kept by statistical outlier removal.");
  m.def("estimate_normals",
        [](const PointsRef& points, int k, const py::object& viewpoint) {
          const Eigen::Vector3d v = vector_from(viewpoint, 3, "viewpoint");
          py::gil_scoped_release release;
          return cloud::estimate_normals(points, k, v);
        },
        py::arg("points"), py::arg("k"), py::arg("viewpoint"), "(N, 3) unit normals by PCA over k neighbours, facing viewpoint.");

  py::class_<cloud::PlaneFit>(m, "PlaneFit", "A plane normal . p + offset = 0 and its inliers; no plane: inliers empty.")
      .def_readonly("normal", &cloud::PlaneFit::normal, "(3) unit normal; zero when no plane was found")
      .def_readonly("offset", &cloud::PlaneFit::offset, "[m], normal . p + offset = 0")
      .def_property_readonly(
          "inliers", [](const cloud::PlaneFit& f) {
            return Eigen::VectorXi::Map(f.inliers.data(), static_cast<Eigen::Index>(f.inliers.size()))
                .cast<std::int64_t>()
                .eval();
          },
          "(M,) indices of the inliers, ascending; empty when no plane was found")
      .def_readonly("rms", &cloud::PlaneFit::rms, "[m] RMS distance of the inliers to the plane")
      .def("__repr__", [](const cloud::PlaneFit& f) {
        return "PlaneFit(normal=[" + std::to_string(f.normal.x()) + ", " + std::to_string(f.normal.y()) + ", " +
               std::to_string(f.normal.z()) + "], offset=" + std::to_string(f.offset) +
               ", inliers=" + std::to_string(f.inliers.size()) + ", rms=" + std::to_string(f.rms) + ")";
      });
  m.def("fit_plane",
        [](const PointsRef& points, double distance_threshold, int max_iterations, std::uint64_t seed,
           const py::object& axis, double max_angle) {
          const Eigen::Vector3d a = vector_from(axis, 3, "axis");
          py::gil_scoped_release release;
          return cloud::fit_plane(points, distance_threshold, max_iterations, seed, a, max_angle);
        },
        py::arg("points"), py::arg("distance_threshold"), py::arg("max_iterations"), py::arg("seed"),
        py::arg("axis") = Eigen::Vector3d::Zero().eval(), py::arg("max_angle") = 0.0,
        "RANSAC plane (PCL), refit by least squares on its inliers; with a non-zero axis only normals within "
        "max_angle [rad] of +-axis. Deterministic for a seed.");

  py::enum_<cloud::GraspView>(m, "GraspView")
      .value("camera", cloud::GraspView::kCamera)
      .value("top_down", cloud::GraspView::kTopDown);
  py::class_<cloud::GraspCandidate>(m, "GraspCandidate", "A parallel-jaw grasp: TCP pose (z approach, y closing).")
      .def_readonly("pose", &cloud::GraspCandidate::pose)
      .def_readonly("width", &cloud::GraspCandidate::width)
      .def_readonly("score", &cloud::GraspCandidate::score)
      .def_readonly("view", &cloud::GraspCandidate::view)
      .def_readonly("contact_a", &cloud::GraspCandidate::contact_a)
      .def_readonly("contact_b", &cloud::GraspCandidate::contact_b);
  py::class_<cloud::GraspOptions>(m, "GraspOptions", "Hand model and search settings of grasp_candidates.")
      .def(py::init<>())
      .def_readwrite("per_view", &cloud::GraspOptions::per_view)
      .def_readwrite("seeds", &cloud::GraspOptions::seeds)
      .def_readwrite("max_width", &cloud::GraspOptions::max_width)
      .def_readwrite("clearance", &cloud::GraspOptions::clearance)
      .def_readwrite("friction_cone", &cloud::GraspOptions::friction_cone)
      .def_readwrite("finger_length", &cloud::GraspOptions::finger_length)
      .def_readwrite("finger_thickness", &cloud::GraspOptions::finger_thickness)
      .def_readwrite("finger_breadth", &cloud::GraspOptions::finger_breadth)
      .def_readwrite("palm_depth", &cloud::GraspOptions::palm_depth)
      .def_readwrite("palm_width", &cloud::GraspOptions::palm_width)
      .def_readwrite("palm_breadth", &cloud::GraspOptions::palm_breadth)
      .def_readwrite("palm_reach", &cloud::GraspOptions::palm_reach)
      .def_readwrite("table_height", &cloud::GraspOptions::table_height)
      .def_readwrite("table_clearance", &cloud::GraspOptions::table_clearance)
      .def_readwrite("collision_tolerance", &cloud::GraspOptions::collision_tolerance)
      .def_readwrite("solid_below_surface", &cloud::GraspOptions::solid_below_surface)
      .def_readwrite("min_separation", &cloud::GraspOptions::min_separation)
      .def_readwrite("seed", &cloud::GraspOptions::seed);
  m.def("grasp_candidates",
        [](const PointsRef& points, const PointsRef& normals, const py::object& camera_position, const PointsRef& obstacles,
           const cloud::GraspOptions& options) {
          const Eigen::Vector3d camera = vector_from(camera_position, 3, "camera_position");
          py::gil_scoped_release release;
          return cloud::grasp_candidates(points, normals, camera, obstacles, options);
        },
        py::arg("points"), py::arg("normals"), py::arg("camera_position"), py::arg("obstacles"), py::arg("options"),
        "Parallel-jaw candidates, up to options.per_view from the camera's view and from straight down.");
}

}  // namespace d2f::bindings

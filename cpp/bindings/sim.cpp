// Bindings of d2f::sim (conversions only) as the submodule d2f._core.sim. Docstrings restate the
// contracts of world.hpp and scene.hpp. Long calls (build, step, trajectories, pushes, render)
// release the GIL.
#include <d2f/sim/scene.hpp>
#include <d2f/sim/world.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"

namespace py = pybind11;

namespace d2f::bindings {
namespace {

using namespace d2f::sim;
using VectorRef = Eigen::Ref<const Eigen::VectorXd>;

Pose to_pose4(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* name) {
  if (m.rows() != 4 || m.cols() != 4)
    throw std::invalid_argument(std::string("expected ") + name + " of shape (4, 4), got (" + std::to_string(m.rows()) + ", " +
                                std::to_string(m.cols()) + ")");
  return m;
}

Eigen::Matrix3d to_mat3(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* name) {
  if (m.rows() != 3 || m.cols() != 3)
    throw std::invalid_argument(std::string("expected ") + name + " of shape (3, 3), got (" + std::to_string(m.rows()) + ", " +
                                std::to_string(m.cols()) + ")");
  return m;
}

Eigen::Vector3d to_vec3(const VectorRef& v, const char* name) {
  if (v.size() != 3) throw std::invalid_argument(std::string("expected ") + name + " with 3 values, got " + std::to_string(v.size()));
  return v;
}

// WorldState values: a real 1-D array-like (check_real_array), as a std::vector.
std::vector<double> values_from(py::handle obj) {
  const auto a = real_array<double>(obj, 1, 1, "values");
  return std::vector<double>(a.data(), a.data() + a.shape(0));
}

// A numpy view of a vector member of an image, kept alive by the image.
template <typename T>
py::array view(std::vector<T>& data, std::vector<py::ssize_t> shape, py::handle owner) {
  return py::array_t<T>(shape, data.data(), owner);
}

const Camera& pick_camera(const World& w, const py::object& camera) {
  if (py::isinstance<py::str>(camera)) return w.cameras()[w.camera_index(camera.cast<std::string>())];
  return camera.cast<const Camera&>();
}

}  // namespace

void bind_sim(py::module_& parent) {
  py::module_ m = parent.def_submodule("sim", "Bullet simulation: scenes, the Franka, grasping, pushing, RGB-D cameras.");

  py::class_<Camera>(m, "Camera", "A pinhole camera: OpenCV convention, K 3x3, T_robot_cam camera -> robot base.")
      .def(py::init([](const py::object& width, const py::object& height, const Eigen::Ref<const Eigen::MatrixXd>& K,
                       const Eigen::Ref<const Eigen::MatrixXd>& T_robot_cam, const std::string& name, double near, double far) {
             Camera c;
             c.width = int_from(width, "width");
             c.height = int_from(height, "height");
             c.K = to_mat3(K, "K");
             c.T_robot_cam = to_pose4(T_robot_cam, "T_robot_cam");
             c.name = name;
             c.near = near;
             c.far = far;
             return c;
           }),
           py::kw_only(), py::arg("width"), py::arg("height"), py::arg("K"), py::arg("T_robot_cam"), py::arg("name") = "camera",
           py::arg("near") = 0.01, py::arg("far") = 10.0)
      .def_readwrite("name", &Camera::name)
      .def_property(
          "width", [](const Camera& c) { return c.width; },
          [](Camera& c, const py::object& v) { c.width = int_from(v, "width"); })
      .def_property(
          "height", [](const Camera& c) { return c.height; },
          [](Camera& c, const py::object& v) { c.height = int_from(v, "height"); })
      .def_property(
          "K", [](const Camera& c) { return c.K; },
          [](Camera& c, const Eigen::Ref<const Eigen::MatrixXd>& K) { c.K = to_mat3(K, "K"); }, "3x3 intrinsics")
      .def_property(
          "T_robot_cam", [](const Camera& c) { return c.T_robot_cam; },
          [](Camera& c, const Eigen::Ref<const Eigen::MatrixXd>& T) { c.T_robot_cam = to_pose4(T, "T_robot_cam"); },
          "4x4 camera -> robot base")
      .def_readwrite("near", &Camera::near, "[m]")
      .def_readwrite("far", &Camera::far, "[m]")
      .def("__repr__", [](const Camera& c) {
        return "Camera(name='" + c.name + "', width=" + std::to_string(c.width) + ", height=" + std::to_string(c.height) + ")";
      });

  py::class_<RgbdImage>(m, "RgbdImage", "One rendered view: rgb (H,W,3) uint8, depth (H,W) float32 [m] (0 = no hit), seg (H,W) int32.")
      .def_readonly("width", &RgbdImage::width)
      .def_readonly("height", &RgbdImage::height)
      .def_property_readonly("rgb", [](py::object self) {
        auto& i = self.cast<RgbdImage&>();
        return view(i.rgb, {i.height, i.width, 3}, self);
      })
      .def_property_readonly("depth", [](py::object self) {
        auto& i = self.cast<RgbdImage&>();
        return view(i.depth, {i.height, i.width}, self);
      })
      .def_property_readonly("seg", [](py::object self) {
        auto& i = self.cast<RgbdImage&>();
        return view(i.seg, {i.height, i.width}, self);
      });

  py::enum_<ActionStatus>(m, "ActionStatus", "How a long action ended.")
      .value("completed", ActionStatus::kCompleted, "ran to the end")
      .value("blocked", ActionStatus::kBlocked, "did not start: the pusher's start pose overlaps an object")
      .value("unstable", ActionStatus::kUnstable, "non-finite or exploding state; the world was restored")
      .value("unreachable", ActionStatus::kUnreachable, "no IK solution along the robot's push path");

  py::class_<TrajectoryResult>(m, "TrajectoryResult", "Result of World.follow_trajectory.")
      .def_readonly("status", &TrajectoryResult::status)
      .def_readonly("steps", &TrajectoryResult::steps)
      .def_readonly("max_tracking_error", &TrajectoryResult::max_tracking_error, "[rad]")
      .def_readonly("final_tracking_error", &TrajectoryResult::final_tracking_error, "[rad]");
  py::class_<PushResult>(m, "PushResult", "Result of World.push.")
      .def_readonly("status", &PushResult::status)
      .def_readonly("steps", &PushResult::steps)
      .def_readonly("distance", &PushResult::distance, "[m] travelled along the push");
  py::class_<GripperResult>(m, "GripperResult", "Result of World.gripper_open / gripper_close.")
      .def_readonly("steps", &GripperResult::steps)
      .def_readonly("width", &GripperResult::width, "[m] finger opening at the end");
  py::class_<ClothDragResult>(m, "ClothDragResult", "Result of World.drag_cloth.")
      .def_readonly("status", &ClothDragResult::status)
      .def_readonly("steps", &ClothDragResult::steps);
  py::class_<TaskResult>(m, "TaskResult", "Result of World.success: the paper's test and the measured quantities.")
      .def_readonly("success", &TaskResult::success)
      .def_readonly("value", &TaskResult::value)
      .def_readonly("value2", &TaskResult::value2)
      .def_readonly("message", &TaskResult::message)
      .def("__bool__", [](const TaskResult& r) { return r.success; })
      .def("__repr__", [](const TaskResult& r) { return std::string("TaskResult(success=") + (r.success ? "True" : "False") + ", '" + r.message + "')"; });

  py::class_<WorldState>(m, "WorldState", "Full dynamic state of a World (opaque values) and its world's layout "
                                          "fingerprint (0: unknown, not checked); picklable.")
      .def(py::init([](double time, const py::object& values, std::uint64_t layout) {
             return WorldState{time, values_from(values), layout};
           }),
           py::arg("time"), py::arg("values"), py::arg("layout") = 0)
      .def_readonly("time", &WorldState::time)
      .def_readonly("layout", &WorldState::layout)
      .def_property_readonly("values", [](const WorldState& s) { return Eigen::Map<const Eigen::VectorXd>(s.values.data(), static_cast<Eigen::Index>(s.values.size())); })
      .def(py::pickle([](const WorldState& s) { return py::make_tuple(s.time, s.values, s.layout); },
                      [](py::tuple t) {
                        if (t.size() != 2 && t.size() != 3) throw std::invalid_argument("WorldState: expected (time, values[, layout])");
                        return WorldState{t[0].cast<double>(), values_from(t[1]),
                                          t.size() == 3 ? t[2].cast<std::uint64_t>() : 0};
                      }));

  py::class_<World>(m, "World",
                    "The Bullet world of a scene. Not thread-safe per instance.\n"
                    "World(path, seed=0, robots_dir=''): load, check and sample a scene file and build it.")
      .def(py::init([](const std::string& path, std::uint64_t seed, const std::string& robots_dir) {
             SceneOptions o;
             o.robots_dir = robots_dir;
             py::gil_scoped_release release;
             return World::from_scene_file(path, seed, o);
           }),
           py::arg("path"), py::arg("seed") = 0, py::arg("robots_dir") = "")
      .def_property_readonly("scene_name", [](const World& w) { return w.scene().name; })
      .def_property_readonly("time", &World::time, "[s]")
      .def_property_readonly("timestep", &World::timestep, "[s]")
      .def("step", &World::step, py::arg("steps") = 1, py::call_guard<py::gil_scoped_release>(), "Advance by fixed steps.")
      .def_property_readonly("body_names", &World::body_names)
      .def("body_pose", &World::body_pose, py::arg("body"), "4x4 pose of a rigid body in the world.")
      .def("body_velocity", &World::body_velocity, py::arg("body"), "(6) twist [v; w] of the body frame origin, world axes.")
      .def("set_body_pose", [](World& w, const std::string& body, const Eigen::Ref<const Eigen::MatrixXd>& pose) { w.set_body_pose(body, to_pose4(pose, "pose")); },
           py::arg("body"), py::arg("pose"), "Place a rigid body at rest (setup, not an action).")
      .def("apply_force",
           [](World& w, const std::string& object, const std::string& link, const VectorRef& force, const VectorRef& point) {
             w.apply_force(object, link, to_vec3(force, "force"), to_vec3(point, "point"));
           },
           py::arg("object"), py::arg("link"), py::arg("force"), py::arg("point"),
           "Apply a force [N] at a world point [m] during the next step (link '' for a rigid body or a base).")
      .def_property_readonly("articulation_names", &World::articulation_names)
      .def("joint_names", &World::joint_names, py::arg("articulation"))
      .def("joint_positions", &World::joint_positions, py::arg("articulation"))
      .def("joint_velocities", &World::joint_velocities, py::arg("articulation"))
      .def("link_pose", &World::link_pose, py::arg("articulation"), py::arg("link"))
      .def("set_joint_positions", &World::set_joint_positions, py::arg("articulation"), py::arg("q"))
      .def_property_readonly("has_robot", &World::has_robot)
      .def_property_readonly("robot_base_pose", &World::robot_base_pose)
      .def_property_readonly("robot_q", &World::robot_q, "(N) arm joint positions [rad or m]")
      .def_property_readonly("robot_qd", &World::robot_qd, "(N) arm joint velocities")
      .def_property_readonly("gripper_width", &World::gripper_width, "[m]")
      .def("robot_link_pose", &World::robot_link_pose, py::arg("link"))
      .def("set_robot_q", &World::set_robot_q, py::arg("q"), "Reset the arm at rest (setup, not an action).")
      .def("set_robot_targets",
           [](World& w, const VectorRef& q, const py::object& qd) {
             w.set_robot_targets(q, qd.is_none() ? Eigen::VectorXd::Zero(q.size()) : vector_from(qd, q.size(), "qd"));
           },
           py::arg("q"), py::arg("qd") = py::none(),
           "Set the arm's joint-motor targets (q (N) clamped into the limits, qd (N) or zeros), held by step().")
      .def("set_robot_torques", &World::set_robot_torques, py::arg("tau"),
           "Torque control of the arm: (N) joint torques [N m] on top of gravity compensation, held by every following step "
           "until set_robot_targets returns the arm to its motors.")
      .def_property_readonly("robot_torque_control", &World::robot_torque_control,
                             "Whether the arm is under torque control (set_robot_torques).")
      .def("follow_trajectory",
           [](World& w, const VectorRef& times, const Eigen::Ref<const Eigen::MatrixXd>& q, double settle_time, double kp, double kd) {
             TrajectoryOptions o;
             o.settle_time = settle_time;
             o.kp = kp;
             o.kd = kd;
             py::gil_scoped_release release;
             return w.follow_trajectory(times, q, o);
           },
           py::arg("times"), py::arg("q"), py::kw_only(), py::arg("settle_time") = TrajectoryOptions{}.settle_time,
           py::arg("kp") = TrajectoryOptions{}.kp, py::arg("kd") = TrajectoryOptions{}.kd,
           "Follow a timed joint trajectory (times (K,) [s] from now, q (K,7)) with effort-limited joint motors.")
      .def("follow_joint_trajectory",
           [](World& w, const d2f::spline::JointTrajectory& trajectory, double settle_time, double kp, double kd) {
             TrajectoryOptions o;
             o.settle_time = settle_time;
             o.kp = kp;
             o.kd = kd;
             py::gil_scoped_release release;
             return w.follow_trajectory(trajectory, o);
           },
           py::arg("trajectory"), py::kw_only(), py::arg("settle_time") = TrajectoryOptions{}.settle_time,
           py::arg("kp") = TrajectoryOptions{}.kp, py::arg("kd") = TrajectoryOptions{}.kd,
           "Follow a d2f JointTrajectory (e.g. a Plan's .trajectory) from now with effort-limited joint motors.")
      .def("gripper_open", &World::gripper_open, py::arg("width") = 0.08, py::arg("duration") = 0.5,
           py::call_guard<py::gil_scoped_release>())
      .def("gripper_close", &World::gripper_close, py::arg("force") = 40.0, py::arg("duration") = 0.6,
           py::call_guard<py::gil_scoped_release>(), "Close with a force [N] per finger; grasping is by contact and friction.")
      .def("pinch_cloths", &World::pinch_cloths, "Anchor the cloth nodes between the closed fingers; returns the nodes held.")
      .def_property_readonly("cloth_names", &World::cloth_names)
      .def("cloth_pose", &World::cloth_pose, py::arg("cloth"), "4x4 sampled placement pose of the cloth's rest patch.")
      .def("cloth_nodes", &World::cloth_nodes, py::arg("cloth"), "(N, 3) node positions [m].")
      .def("cloth_velocities", &World::cloth_velocities, py::arg("cloth"), "(N, 3) node velocities [m/s].")
      .def("cloth_faces", &World::cloth_faces, py::arg("cloth"), "(F, 3) node indices of the cloth's triangles.")
      .def("cloth_anchored", &World::cloth_anchored, py::arg("cloth"), "Nodes held by the robot's pinch.")
      .def("set_cloth_nodes", &World::set_cloth_nodes, py::arg("cloth"), py::arg("positions"),
           "Place the nodes (N, 3) [m] at rest (setup, not an action).")
      .def("drag_cloth", &World::drag_cloth, py::arg("cloth"), py::arg("nodes"), py::arg("displacement"), py::arg("duration"),
           py::call_guard<py::gil_scoped_release>(),
           "Scripted hand: move `nodes` kinematically by `displacement` [m] over `duration` [s], simulating the rest;\n"
           "they stay held there until release_cloth.")
      .def("release_cloth", &World::release_cloth, py::arg("cloth"))
      .def("push",
           [](World& w, double c_x, double c_y, double dir_x, double dir_y, double distance, const py::object& on_step,
              int every) {
             std::function<void()> hook;
             if (!on_step.is_none()) {
               if (!PyCallable_Check(on_step.ptr())) throw std::invalid_argument("push: on_step must be callable or None");
               hook = [on_step]() {
                 py::gil_scoped_acquire gil;
                 on_step();
               };
             }
             py::gil_scoped_release release;
             return w.push(c_x, c_y, dir_x, dir_y, distance, hook, every);
           },
           py::arg("c_x"), py::arg("c_y"), py::arg("dir_x"), py::arg("dir_y"), py::arg("distance"),
           py::arg("on_step") = py::none(), py::arg("every") = 8,
           "Push primitive (paper Sec. III-C): lower the pusher at (c_x, c_y), move it `distance` along (dir_x, dir_y), lift.\n"
           "on_step(): called every `every` steps while the pusher moves and once after it is parked (e.g. to render\n"
           "the push); it must not step or change the world.")
      .def_property_readonly("cameras", &World::cameras)
      .def("camera", [](const World& w, const std::string& name) { return w.cameras()[w.camera_index(name)]; }, py::arg("name"))
      .def("render",
           [](const World& w, const py::object& camera) {
             const Camera c = pick_camera(w, camera);
             py::gil_scoped_release release;
             return w.render(c);
           },
           py::arg("camera"), "Render RGB, depth [m] and segmentation from a Camera or a scene camera's name.")
      .def("set_visible", &World::set_visible, py::arg("object"), py::arg("visible"),
           "Show or hide an object in rendered images only: a label or a prefix ('robot' hides the robot).")
      .def_property_readonly("segmentation_labels", &World::segmentation_labels, "segmentation id -> label ('' for 0)")
      .def("segmentation_id", &World::segmentation_id, py::arg("object"), py::arg("link") = "")
      .def("save_state", &World::save_state)
      .def("restore_state", &World::restore_state, py::arg("state"))
      .def("success", &World::success, "The task's success test (paper thresholds).");

  m.def("look_at",
        [](const VectorRef& eye, const VectorRef& target, const VectorRef& up) {
          return look_at(to_vec3(eye, "eye"), to_vec3(target, "target"), to_vec3(up, "up"));
        },
        py::arg("eye"), py::arg("target"), py::arg("up") = Eigen::Vector3d::UnitZ().eval(),
        "T_robot_cam (OpenCV axes) of a camera at `eye` looking at `target`.");
}

}  // namespace d2f::bindings

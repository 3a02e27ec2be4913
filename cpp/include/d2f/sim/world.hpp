#pragma once
/// @file
/// The Bullet world of a scene: rigid objects, articulated objects and the Franka as multibodies,
/// joint position control with effort limits, physical grasping by finger contact and friction, the
/// push primitive, RGB-D-segmentation rendering on the CPU, save/restore of the full state and the
/// task's success test.
///
/// Model vs workspace (docs/style.rst 6): the sampled `Scene` is the immutable model; the World owns the
/// simulation state and the render buffers. Stepping does not allocate after the first contacts.
/// Determinism: the physics is single-threaded with a fixed step; the renderer shades half of the rows
/// on one worker thread of its own (each pixel is computed alone, so the split changes nothing). The
/// same scene, seed and calls give bit-identical states and images. One World must not be used from
/// two threads at once.

#include <d2f/sim/scene.hpp>
#include <d2f/spline/joint_trajectory.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace d2f::sim {

/// One rendered view. Row-major images, H = `height`, W = `width`.
struct RgbdImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< H×W×3 RGB
  std::vector<float> depth;       ///< H×W z-depth along the optical axis [m], 0 where nothing is hit
  std::vector<std::int32_t> seg;  ///< H×W segmentation id (0 = nothing; see World::segmentation_labels)
};

/// How a long action (trajectory, gripper, push) ended. Failure is a value (docs/style.rst 10).
enum class ActionStatus {
  kCompleted,  ///< ran to the end
  kBlocked,    ///< did not start: the pusher's start pose overlaps an object
  kUnstable,   ///< the simulation produced a non-finite or exploding state; the world was restored
  kUnreachable,  ///< did not start: no inverse-kinematics solution along the robot's push path
};

/// Result of `World::follow_trajectory`.
struct TrajectoryResult {
  ActionStatus status = ActionStatus::kCompleted;
  int steps = 0;                      ///< physics steps taken
  double max_tracking_error = 0.0;    ///< max over steps of ‖q_ref − q‖∞ [rad]
  double final_tracking_error = 0.0;  ///< ‖q_end − q‖∞ after settling [rad]
};

/// Result of `World::push`.
struct PushResult {
  ActionStatus status = ActionStatus::kCompleted;
  int steps = 0;
  double distance = 0.0;  ///< distance travelled by the pusher along the push [m]
};

/// Result of `World::success`.
struct TaskResult {
  bool success = false;
  double value = 0.0;      ///< the judged quantity: Push-T position error [m]; oven/door angle [rad]; drawer fraction; bread: distance to the bowl axis [m]
  double value2 = 0.0;     ///< Push-T angle error [rad]; bread: height above the bowl frame [m]
  std::string message;     ///< a sentence saying what was measured
};

/// Full dynamic state of a world (poses, velocities, joint states, controller targets, time).
/// Opaque values; restore it only into a world built from the same scene and seed.
struct WorldState {
  double time = 0.0;
  std::vector<double> values;
  /// Fingerprint of the world's structure (bodies, articulations and their links, robot, pusher) that
  /// saved it; `restore_state` refuses a state with another one. 0: unknown, not checked.
  std::uint64_t layout = 0;
};

/// Result of `World::drag_cloth`.
struct ClothDragResult {
  ActionStatus status = ActionStatus::kCompleted;  ///< kUnstable: the world was restored
  int steps = 0;
};

/// Settings of `World::follow_trajectory`.
struct TrajectoryOptions {
  double settle_time = 0.25;  ///< [s] held at the last waypoint after the end
  double kp = 0.3;            ///< position gain of Bullet's joint motor (fraction of the error per step)
  double kd = 1.0;            ///< velocity gain
};

/// Result of `World::gripper_open` and `World::gripper_close`.
struct GripperResult {
  int steps = 0;
  double width = 0.0;  ///< finger opening at the end [m]
};

class World {
 public:
  /// Builds the world of `sample_scene(scene, seed)`.
  /// @throws std::invalid_argument if the robot URDF cannot be loaded or a mesh cannot be read.
  static World from_scene(const Scene& scene, std::uint64_t seed = 0);
  /// Loads, samples and builds a scene file. @throws as `load_scene_file` and `from_scene`.
  static World from_scene_file(const std::string& path, std::uint64_t seed = 0,
                               const SceneOptions& options = SceneOptions{});

  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  /// The sampled scene this world was built from.
  const Scene& scene() const;
  /// Simulated time [s] and the fixed step [s].
  double time() const;
  double timestep() const;

  /// Advances the simulation by `steps` fixed steps, holding the current controller targets.
  /// @throws std::invalid_argument if steps < 0.
  void step(int steps = 1);

  // ---- rigid bodies
  /// Names of the rigid bodies (scene order).
  std::vector<std::string> body_names() const;
  /// Pose of a rigid body's frame in the world. @throws std::invalid_argument for an unknown name.
  Pose body_pose(const std::string& body) const;
  /// (6) twist of a rigid body [v (of its frame origin); ω], world axes.
  Eigen::Matrix<double, 6, 1> body_velocity(const std::string& body) const;
  /// Places a rigid body at rest (setting up initial states; not an action).
  void set_body_pose(const std::string& body, const Pose& pose);
  /// Applies a force [N] at a world point [m] to a body or an articulation link during the next step.
  /// `link` is "" for a rigid body or an articulation's base. @throws on unknown names or a non-finite input.
  void apply_force(const std::string& object, const std::string& link, const Eigen::Vector3d& force,
                   const Eigen::Vector3d& point);

  // ---- articulated objects
  std::vector<std::string> articulation_names() const;
  /// Joint names of an articulation, in link order.
  std::vector<std::string> joint_names(const std::string& articulation) const;
  /// Joint positions [rad or m] and velocities of an articulation, in link order.
  Eigen::VectorXd joint_positions(const std::string& articulation) const;
  Eigen::VectorXd joint_velocities(const std::string& articulation) const;
  /// Pose of an articulation's link frame ("base" for the base) in the world.
  Pose link_pose(const std::string& articulation, const std::string& link) const;
  /// Sets joint positions at rest (setting up initial states). @throws on a bad size or NaN.
  void set_joint_positions(const std::string& articulation, const Eigen::Ref<const Eigen::VectorXd>& q);

  // ---- robot
  bool has_robot() const;
  /// T_world_robot.
  Pose robot_base_pose() const;
  /// (N) arm joint positions and velocities: every moving joint but the two fingers (the prismatic
  /// joints of leaf links), in URDF depth-first order — 7 for the Franka, a planar base's x, y, yaw too.
  Eigen::VectorXd robot_q() const;
  Eigen::VectorXd robot_qd() const;
  /// Finger opening (sum of the two finger joints) [m].
  double gripper_width() const;
  /// Pose of a robot link (URDF name, e.g. "panda_grasptarget") in the world.
  Pose robot_link_pose(const std::string& link) const;
  /// Resets the arm to `q` (N) at rest and makes it the position target (setup, not an action).
  void set_robot_q(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Sets the arm's joint-motor targets, held by every following `step` (a controller's or an RL
  /// policy's command; `follow_trajectory` sets them itself). The motors are effort-limited.
  /// @param q (N) [rad or m], clamped into the joint limits; @param qd (N) feed-forward velocity.
  /// @throws std::invalid_argument on a bad size or NaN, or without a robot.
  void set_robot_targets(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd);
  /// Torque control of the arm (a compliant controller's command): the joint motors let go and `tau`
  /// (N) [N·m] is applied every following `step`, clamped to the URDF efforts, on top of gravity
  /// compensation of every robot link (as a Franka's torque interface: the command excludes gravity).
  /// Held until `set_robot_targets`, `set_robot_q` or a trajectory returns the arm to its motors.
  /// @throws std::invalid_argument on a bad size or NaN, or without a robot.
  void set_robot_torques(const Eigen::Ref<const Eigen::VectorXd>& tau);
  /// Whether the arm is under torque control (`set_robot_torques`) rather than its position motors.
  bool robot_torque_control() const;
  /// Follows a timed joint trajectory with Bullet joint motors limited by the URDF efforts: the
  /// trajectory's q(τ) and q̇(τ) are the motors' position and velocity targets each step, τ = 0 now,
  /// until its last time plus `options.settle_time`. The sampler is the planner's
  /// (`d2f::spline::JointTrajectory`, a d2f.plan.Plan's `trajectory`), so both follow one motion.
  /// Failure is a status: an unstable simulation restores the state from before the call.
  /// @throws std::invalid_argument if the trajectory or the arm is not 7-dof, the trajectory is empty, starts before τ = 0, or
  ///   the scene has no robot, or the options are out of range.
  TrajectoryResult follow_trajectory(const spline::JointTrajectory& trajectory,
                                     const TrajectoryOptions& options = TrajectoryOptions{});
  /// As above through the waypoints: the C² spline at rest at both ends through (times, q).
  /// @param times (K) strictly increasing [s], times[0] ≥ 0 (relative to now)
  /// @param q (K×7) [rad]
  /// @throws std::invalid_argument on bad shapes, NaN, non-increasing times, or no robot.
  TrajectoryResult follow_trajectory(const Eigen::Ref<const Eigen::VectorXd>& times,
                                     const Eigen::Ref<const Eigen::MatrixXd>& q,
                                     const TrajectoryOptions& options = TrajectoryOptions{});
  /// Opens the fingers to `width` [m] (0 … 0.08) and waits up to `duration` [s] for them to get there.
  GripperResult gripper_open(double width = 0.08, double duration = 0.5);
  /// Closes the fingers with `force` [N] per finger (effort-limited motors; grasping is by contact
  /// and friction) and keeps squeezing afterwards until the gripper is opened. A cloth between the
  /// closed fingers is pinched (`pinch_cloths`); `gripper_open` lets it go.
  GripperResult gripper_close(double force = 40.0, double duration = 0.6);
  /// The pinch: cloth nodes in the box the closed finger pads span follow the left finger through
  /// Bullet deformable anchors until the gripper opens. Called by `gripper_close`. @return nodes held.
  int pinch_cloths();

  // ---- cloths (paper, Tasks "Cover Bowl")
  /// Names of the cloths (scene order).
  std::vector<std::string> cloth_names() const;
  /// The cloth's sampled placement pose (its rest patch's frame). @throws std::invalid_argument for an unknown name.
  Pose cloth_pose(const std::string& cloth) const;
  /// (N×3) node positions [m] and velocities [m/s], node i + j·resolution_x at rest coordinate (i, j).
  Eigen::MatrixXd cloth_nodes(const std::string& cloth) const;
  Eigen::MatrixXd cloth_velocities(const std::string& cloth) const;
  /// (F×3) node indices of the cloth's triangles.
  Eigen::MatrixXi cloth_faces(const std::string& cloth) const;
  /// Nodes held by the robot's pinch.
  int cloth_anchored(const std::string& cloth) const;
  /// Places the nodes at rest (setting up initial states). @throws on a bad shape or non-finite values.
  void set_cloth_nodes(const std::string& cloth, const Eigen::Ref<const Eigen::MatrixXd>& positions);
  /// A scripted hand (the dreamer's): moves `nodes` kinematically along the straight `displacement`
  /// [m] over `duration` [s] while the rest of the world is simulated; they stay held (fixed) there
  /// until `release_cloth`. @throws std::invalid_argument on bad nodes or values.
  ClothDragResult drag_cloth(const std::string& cloth, const std::vector<int>& nodes, const Eigen::Vector3d& displacement,
                             double duration);
  /// Lets go of the nodes held by `drag_cloth`.
  void release_cloth(const std::string& cloth);

  // ---- push primitive (paper Sec. III-C)
  /// Lowers the pusher at (c_x, c_y), moves it by `distance` along the unit direction
  /// (dir_x, dir_y) at the scene's pusher speed, then lifts it away. With `pusher: {body: robot}` the
  /// Franka does it: fingers closed, pointing down, tips at the pusher height, along an IK path.
  /// @throws std::invalid_argument if the scene has no pusher, the direction is zero, distance < 0 or NaN.
  /// `on_step`, if set, is called after every `every`-th simulation step while the pusher moves (and
  /// once after it is parked), e.g. to render the push for tracking; it must not step or change the world.
  /// If it throws, the world is restored to its state before the push and the exception propagates.
  /// @throws std::invalid_argument also if `on_step` is set with `every` < 1 or with the robot as pusher.
  PushResult push(double c_x, double c_y, double dir_x, double dir_y, double distance,
                  const std::function<void()>& on_step = {}, int every = 8);

  // ---- cameras
  const std::vector<Camera>& cameras() const;
  /// Index of a named camera. @throws std::invalid_argument listing the cameras.
  int camera_index(const std::string& name) const;
  /// Renders RGB, depth and segmentation from a camera (headless, CPU, deterministic): a z-buffer
  /// rasteriser over the tessellated primitives (curved surfaces within 0.05 mm) with exact per-pixel
  /// plane depth, solid procedural textures in each body's frame and Lambert shading.
  RgbdImage render(const Camera& camera) const;
  /// As above into `out`; allocation-free when `out` already has the camera's size.
  void render(const Camera& camera, RgbdImage& out) const;
  /// Shows or hides an object in rendered images only (physics is unchanged): a label ("bread",
  /// "oven/door") or a prefix of labels ("robot" for every robot link, "oven" for all its links).
  /// For views without the robot, as the paper's generated videos have (docs/design.rst, the "dreamer").
  /// @throws std::invalid_argument if no label matches.
  void set_visible(const std::string& object, bool visible);
  /// Segmentation id → label ("" for 0, "table", "oven/door", "robot/panda_link3", "pusher").
  const std::vector<std::string>& segmentation_labels() const;
  /// Segmentation id of a rigid body, or of an articulation link ("base" for its base).
  int segmentation_id(const std::string& object, const std::string& link = "") const;

  // ---- state and task
  WorldState save_state() const;
  /// Restores a state from `save_state` of this world, and rebuilds the collision caches, so what
  /// follows a restore is the same whenever the same state is restored.
  /// @throws std::invalid_argument if the state does not belong to this world's scene.
  void restore_state(const WorldState& state);
  /// The task's success test (paper thresholds). @throws d2f::Error if the scene has no task.
  TaskResult success() const;

  struct Impl;

 private:
  explicit World(std::unique_ptr<Impl> impl);
  GripperResult settle_gripper(double duration);  // shared tail of gripper_open / gripper_close
  PushResult push_with_robot(double c_x, double c_y, const Eigen::Vector3d& d, double distance);
  std::unique_ptr<Impl> impl_;
};

}  // namespace d2f::sim

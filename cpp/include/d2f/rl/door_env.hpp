#pragma once
/// @file
/// Open Door as a reinforcement-learning environment on the Bullet world (paper, "How effective is 3D
/// object flow as a reward" and appendix "Open Door Reinforcement Learning Details"): the door of
/// `scenes/open_door.yaml` at a random position and yaw, its lever handle latched until turned, and a
/// robot (any embodiment: a URDF with an arm chain and two finger joints, see `sim::World`) driven by
/// end-effector delta poses through a differential-IK controller. One `step` is one control step: the
/// controller, then `substeps` physics steps; the Python side (d2f.rl.DoorEnv) wraps it as a Gymnasium
/// environment and computes the rewards.
///
/// Controller (the same for every embodiment): the action's delta pose [Δp; Δφ] (world axes) is mapped
/// to joint increments by damped least squares on the KDL chain base → end-effector link,
/// Δq = Jᵀ(JJᵀ + λ²I)⁻¹[Δp; Δφ], scaled down as a whole to the URDF velocity limits over the control
/// period; q + Δq is
/// the target of the World's effort-limited joint motors. A planar base's x, y and yaw joints are on
/// the chain, so a floating-base robot moves its base through the same law.
///
/// Model vs workspace (docs/style.rst 6): the scene and embodiment are fixed at construction; `reset` builds
/// a fresh World (a new door pose); `step` writes into buffers sized at construction.

#include <d2f/kin/robot_model.hpp>
#include <d2f/sim/scene.hpp>
#include <d2f/sim/world.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

namespace d2f::rl {

/// A robot for the door: its URDF, the controlled link and where it stands.
struct Embodiment {
  std::string name;                          ///< e.g. "franka_panda", "spot_arm", "gr1_arm"
  std::string urdf;                          ///< absolute path of the URDF
  std::string base_link;                     ///< the URDF root link (the chain's base)
  std::string ee_link;                       ///< the controlled frame (TCP), a link on the chain from the URDF root
  sim::Pose base_pose = sim::Pose::Identity();  ///< the URDF root in the world
  Eigen::VectorXd q0;                        ///< (N) initial arm configuration [rad or m]
  double gripper_width = 0.08;               ///< initial finger opening [m]
};

/// Settings of `DoorEnv`.
struct DoorEnvOptions {
  int substeps = 8;               ///< physics steps per control step (240 Hz / 8 = 30 Hz control), ≥ 1
  int horizon = 500;              ///< control steps per episode (paper appendix: episode horizon 500)
  double success_angle = 0.3;     ///< hinge angle of success [rad] (paper: 0.3 rad, 17°)
  double max_translation = 0.015; ///< end-effector translation per control step at |action| = 1 [m]
  double max_rotation = 0.08;     ///< end-effector rotation per control step at |action| = 1 [rad]
  double damping = 0.05;          ///< λ of the damped least squares
  double grasp_force = 40.0;      ///< finger force while the gripper action is > 0 [N]
  int solver_iterations = 20;     ///< Bullet solver iterations (0: the scene's)
  Eigen::Vector3d handle_point = Eigen::Vector3d(-0.10, 0.125, 0.0);  ///< the handle's grip point in its link frame [m] (robosuite door_lock.xml's door_handle site: near the lever's tip)
};

/// Result of one `DoorEnv::step`.
struct DoorStep {
  double hinge = 0.0;      ///< door angle [rad]
  double handle = 0.0;     ///< handle angle [rad]
  bool success = false;    ///< hinge ≥ success_angle
  bool truncated = false;  ///< the horizon was reached
  bool unstable = false;   ///< the simulation produced a non-finite state (end the episode)
  int steps = 0;           ///< control steps since reset
};

class DoorEnv {
 public:
  /// The action size: 3 translation + 3 rotation (each in [−1, 1], scaled by the options) + 1 gripper
  /// (> 0 closes with `grasp_force`, ≤ 0 opens).
  static constexpr int kActionDim = 7;

  /// @param scene the Open Door scene (its task names the door and hinge; the hinge's latch names the handle)
  /// @throws std::invalid_argument if the scene has no articulated door task, the embodiment's URDF or
  ///   chain cannot be loaded, the chain's joint count differs from the World's arm, q0 has the wrong
  ///   size, or an option is out of range.
  DoorEnv(const sim::Scene& scene, const Embodiment& embodiment, const DoorEnvOptions& options = DoorEnvOptions{});
  DoorEnv(DoorEnv&&) noexcept;
  DoorEnv& operator=(DoorEnv&&) noexcept;
  ~DoorEnv();

  const Embodiment& embodiment() const;
  const DoorEnvOptions& options() const;
  /// Arm joints N (the chain base → ee_link).
  int dof() const;
  /// Observation size 2N + 22 (see `observation`).
  int observation_dim() const;

  /// Builds a fresh world with the door drawn from `seed` and the robot at q0. @return the observation.
  Eigen::VectorXd reset(std::uint64_t seed);
  /// One control step. @param action (7), entries clamped into [−1, 1].
  /// @throws std::invalid_argument on a wrong size or a non-finite value.
  DoorStep step(const Eigen::Ref<const Eigen::VectorXd>& action);

  /// The state (paper appendix: proprioception + the door's joint angles and handle pose):
  /// q (N), q̇ (N), end-effector position (3) and quaternion (x, y, z, w) (4), finger opening (1),
  /// door frame position (3), handle point (3), handle − ee (3), door − ee (3), hinge and handle angles (2).
  Eigen::VectorXd observation() const;

  sim::World& world();
  const sim::World& world() const;
  /// End-effector pose in the world.
  sim::Pose ee_pose() const;
  /// The door's frame (its articulation base) and its moving panel's link frame, in the world.
  sim::Pose door_pose() const;
  sim::Pose panel_pose() const;
  /// The handle's grip point in the world [m].
  Eigen::Vector3d handle_position() const;
  double hinge() const;
  double handle() const;
  int steps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace d2f::rl

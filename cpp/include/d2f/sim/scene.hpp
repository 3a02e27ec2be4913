#pragma once
/// @file
/// A simulation scene as plain data: the table or platform, rigid objects, articulated objects,
/// the robot, a pusher, cameras, randomisation ranges and the task's success test. Scenes are read
/// from YAML (`load_scene_file`, `parse_scene`), checked against the schema (an error names the bad
/// field by its path, e.g. `bodies[2].mass`), and made concrete for one seed by `sample_scene`.
///
/// Conventions (docs/design.rst): SI units (metres, kilograms, seconds, radians); poses are 4×4 transforms
/// of a local frame in the scene's world frame; the robot's base pose places the robot in that world
/// (identity in the shipped scenes, so world = robot frame); cameras follow OpenCV (x right, y down,
/// z forward) and are placed by `T_robot_cam` (camera → robot base).

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace d2f::sim {

/// A 4×4 homogeneous transform [m].
using Pose = Eigen::Matrix4d;

/// Kinds of collision and render primitives. Compounds are lists of shapes.
enum class ShapeType {
  kBox,       ///< `size` (x, y, z) full extents
  kCylinder,  ///< `radius`, `length` along local z
  kSphere,    ///< `radius`
  kCapsule,   ///< `radius`, `length` of the cylindrical part along local z
  kMesh,      ///< OBJ file: one convex hull per object/group (a pre-decomposed mesh), rendered as triangles
};

/// One primitive of a body, in the body's (or link's) frame.
struct Shape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box full extents [m]
  double radius = 0.0;                             ///< [m]
  double length = 0.0;                             ///< [m]
  std::string mesh_file;                           ///< absolute path of the OBJ file (kMesh)
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
  Pose pose = Pose::Identity();                    ///< shape frame in the body frame
};

/// Procedural surface patterns (solid textures of the body-frame point, so they move with the body).
enum class TexturePattern { kSolid, kChecker, kNoise, kWood };

/// Surface appearance and contact properties of a body or link.
struct Material {
  double friction = 0.8;           ///< Coulomb coefficient (Bullet multiplies the two bodies' values)
  double rolling_friction = 0.0;
  double spinning_friction = 0.0;
  double restitution = 0.0;
  TexturePattern pattern = TexturePattern::kNoise;
  Eigen::Vector3d color = Eigen::Vector3d(0.7, 0.7, 0.7);   ///< RGB in [0, 1]
  Eigen::Vector3d color2 = Eigen::Vector3d(0.3, 0.3, 0.3);  ///< second colour of the pattern
  double texture_scale = 0.02;     ///< feature size of the pattern [m]
  std::uint32_t texture_seed = 0;  ///< seed of the noise pattern
};

/// Uniform ranges added to a pose at sampling time: position offsets [m] and a yaw offset [rad].
/// `arc_*` place the body on a circular arc around `arc_center` instead (radius and angle drawn
/// uniformly), facing the centre, as the paper's toaster oven "in a semi-circular arc ... towards the
/// base of the robot"; the yaw range then perturbs that facing direction.
struct Randomization {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Vector2d y = Eigen::Vector2d::Zero();
  Eigen::Vector2d z = Eigen::Vector2d::Zero();
  Eigen::Vector2d yaw = Eigen::Vector2d::Zero();
  bool arc = false;
  Eigen::Vector2d arc_center = Eigen::Vector2d::Zero();
  Eigen::Vector2d arc_radius = Eigen::Vector2d::Zero();
  Eigen::Vector2d arc_angle = Eigen::Vector2d::Zero();
  bool empty() const;
};

/// A rigid object, or a static one (`is_static`: the table, the platform).
struct Body {
  std::string name;
  bool is_static = false;
  double mass = 0.0;  ///< [kg], > 0 unless static
  std::vector<Shape> shapes;
  Material material;
  Pose pose = Pose::Identity();
  Randomization random;
};

enum class JointType { kRevolute, kPrismatic };

/// A joint of an articulated object, from its parent link to its child link.
struct Joint {
  JointType type = JointType::kRevolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit axis in the child link frame
  Pose origin = Pose::Identity();                   ///< child link frame in the parent frame at q = 0
  double lower = 0.0, upper = 0.0;                  ///< position limits [rad or m], lower < upper
  double damping = 0.0;                             ///< viscous [N·m·s/rad or N·s/m]
  double friction = 0.0;                            ///< Coulomb [N·m or N]
  double spring_stiffness = 0.0;                    ///< [N·m/rad or N/m] towards `spring_rest`
  double spring_rest = 0.0;
  double initial = 0.0;                             ///< position at t = 0
  Eigen::Vector2d initial_range = Eigen::Vector2d::Constant(std::nan(""));  ///< drawn when finite
  /// Latch: this joint is held near `lower` (by a brake of at most `latch_torque`) until the joint
  /// named `latch_joint` of the same object has moved beyond `latch_threshold` (Open Door's handle).
  std::string latch_joint;
  double latch_threshold = 0.0;
  double latch_torque = 0.0;
};

/// A link of an articulated object: geometry in its own frame, attached by a joint to `parent`.
struct Link {
  std::string name;
  std::string parent;  ///< "base" or an earlier link's name
  Joint joint;
  double mass = 0.0;
  std::vector<Shape> shapes;
  Material material;
};

/// An articulated object as a Bullet multibody: a base (fixed or free) and a tree of links.
struct Articulation {
  std::string name;
  bool fixed_base = true;
  double base_mass = 1.0;
  std::vector<Shape> base_shapes;
  Material base_material;
  std::vector<Link> links;
  Pose pose = Pose::Identity();
  Randomization random;
};

/// The robot: a URDF (the Franka Panda), its base pose, and its initial configuration.
struct RobotSpec {
  bool present = false;
  std::string urdf;                   ///< absolute path of the URDF file
  Pose base_pose = Pose::Identity();  ///< robot base in the world
  Eigen::VectorXd q;                  ///< (7) initial arm configuration [rad]
  double gripper_width = 0.08;        ///< initial finger opening [m]
  double finger_friction = 1.5;
};

/// A cloth (paper, Tasks "Cover Bowl": the folded scarf): a rectangular patch of `resolution_x` ×
/// `resolution_y` nodes in Bullet's deformable world, structural and shear springs plus bending springs
/// (btDeformableMassSpringForce), implicit (backward-Euler) integration, contact with the rigid
/// bodies and articulations through signed distance fields, never with the robot (the robot holds it
/// by a pinch: `World::gripper_close` anchors the nodes between its fingers). Its frame: the patch
/// lies in the local x-y plane centred on the origin, the frame's z up.
struct Cloth {
  std::string name;
  Eigen::Vector2d size = Eigen::Vector2d(0.2, 0.2);  ///< full extents along local x and y [m]
  int resolution_x = 11;            ///< nodes along x, >= 2
  int resolution_y = 11;            ///< nodes along y, >= 2
  double mass = 0.05;               ///< total [kg]
  double stretch_stiffness = 200.0; ///< per spring [N/m]
  double bending_stiffness = 0.2;   ///< per bending spring (nodes two apart) [N/m]
  double damping = 0.02;            ///< spring damping [N·s/m]
  double friction = 0.8;            ///< Coulomb coefficient against rigid bodies
  double thickness = 0.006;         ///< collision half-thickness: nodes rest this far above a surface [m]
  Material material;                ///< colour and pattern, in the patch's rest coordinates (it moves with the cloth)
  Pose pose = Pose::Identity();
  Randomization random;
  std::vector<std::string> ignore;  ///< bodies it does not collide with (the dreamer's hand)
};

/// The push primitive's pusher (paper Sec. III-C, Push-T): a cylinder moved along the push as a
/// kinematic body, so the contact with objects is resolved by the solver; or (`use_robot`) the
/// Franka's closed fingers following an IK-planned straight line.
struct PusherSpec {
  bool present = false;
  bool use_robot = false; ///< `body: robot`: push with the Franka's closed fingers, tips at `height`

  double radius = 0.01;   ///< [m]
  double length = 0.05;   ///< [m]
  double height = 0.03;   ///< height of the pusher's lower end above the world z = 0 plane [m]
  double speed = 0.1;     ///< push speed [m/s]
  Material material;
};

/// A pinhole camera: OpenCV convention, `K` 3×3, `T_robot_cam` camera → robot base.
struct Camera {
  std::string name;
  int width = 640;
  int height = 480;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Pose T_robot_cam = Pose::Identity();
  double near = 0.01;  ///< nearest rendered depth [m]
  double far = 10.0;   ///< farthest rendered depth [m]
};

/// The task's success test (paper, Experiments, "Tasks").
/// kOpenCabinet: a side-hinged (vertical-hinge) cupboard door, judged like the oven's (issue 28).
enum class TaskType { kNone, kPushT, kBreadInBowl, kOpenOven, kOpenDrawer, kOpenDoor, kCoverBowl, kOpenCabinet };

struct TaskSpec {
  TaskType type = TaskType::kNone;
  std::string object;                 ///< body (Push-T, bread), articulation (oven, drawer, door) or cloth (cover bowl)
  std::string container;              ///< the bowl (bread in bowl, cover bowl)
  std::string joint;                  ///< the judged joint (oven, drawer, door, cabinet)
  Pose goal = Pose::Identity();       ///< Push-T goal pose of the T-block
  double position_tolerance = 0.02;   ///< Push-T [m], paper: 2 cm
  double angle_tolerance = 0.2617993877991494;  ///< Push-T [rad], paper: 15°
  double threshold = 0.0;             ///< oven/door/cabinet: angle [rad]; drawer: fraction of the travel; cover bowl: covered fraction (paper: 0.25)
  double container_radius = 0.0;      ///< bread in bowl: inner radius of the bowl; cover bowl: radius of its top disk [m]
  double container_height = 0.0;      ///< bread in bowl: rim height above the bowl frame [m]
};

/// Physics settings.
struct PhysicsSpec {
  double timestep = 1.0 / 240.0;  ///< [s]
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);
  int solver_iterations = 30;
};

/// A scene: everything needed to build a World. `sample_scene` resolves the randomisation.
struct Scene {
  std::string name;
  std::string source;  ///< file it was read from ("" for text)
  PhysicsSpec physics;
  std::vector<Body> bodies;
  std::vector<Articulation> articulations;
  std::vector<Cloth> cloths;
  RobotSpec robot;
  PusherSpec pusher;
  std::vector<Camera> cameras;
  TaskSpec task;
};

/// Options of the scene loader.
struct SceneOptions {
  /// Folder holding `<name>/<name>.urdf` for `robot: {model: name}`. Empty: `<scene dir>/../robots`.
  std::string robots_dir;
};

/// Reads and checks a scene file. Relative mesh paths resolve against the file's folder.
/// @throws std::invalid_argument if the file is missing, is not YAML, or breaks the schema; the message
///   names the field (`bodies[1].shapes[0].type: unknown shape "cone"; expected box, ...`).
Scene load_scene_file(const std::string& path, const SceneOptions& options = SceneOptions{});

/// Parses and checks scene YAML text; relative paths resolve against `base_dir`. @throws as above.
Scene parse_scene(const std::string& yaml, const std::string& base_dir = ".", const SceneOptions& options = SceneOptions{});

/// Largest shape extent, radius or length [m], and largest |translation| of a pose [m], accepted in a
/// scene: Bullet's bounding boxes and contacts overflow to NaN for sizes near 1e308.
constexpr double kMaxSceneLength = 100.0;
/// Largest |translation| of a body, articulation or shape pose [m].
constexpr double kMaxScenePosition = 1000.0;
/// Masses [kg] of dynamic bodies and links must lie in [kMinSceneMass, kMaxSceneMass].
constexpr double kMinSceneMass = 1e-6;
constexpr double kMaxSceneMass = 1e5;

/// Checks the sizes and masses of a scene built in code or parsed from a file: shape extents, radii,
/// lengths and mesh scales finite in (0, kMaxSceneLength] (mesh scale (0, 1e3]), pose translations
/// within kMaxScenePosition, dynamic masses in [kMinSceneMass, kMaxSceneMass], physics timestep in
/// (0, 0.1] s, |gravity| ≤ 1000, material texture_scale in [1e-4, 1e4] m, frictions in [0, 1e3] and
/// restitution in [0, 1], joint limits within ±1e3 rad (revolute) or ±kMaxSceneLength (prismatic),
/// joint damping, friction, stiffness and latch torque in [0, 1e6], a non-zero joint axis, robot q
/// within ±1e3 rad. `parse_scene` and `World::from_scene` call it.
/// @throws std::invalid_argument naming the body, link or shape and the value.
void check_scene(const Scene& scene);

/// The scene with every randomisation range drawn from `seed` (same scene and seed → same result).
Scene sample_scene(const Scene& scene, std::uint64_t seed);

/// A 4×4 pose from a translation [m] and roll-pitch-yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)).
Pose pose_from_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

/// A camera pose T_robot_cam (OpenCV axes) looking from `eye` at `target`, `up` roughly upwards.
/// @throws std::invalid_argument if eye == target or up is parallel to the viewing direction.
Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up);

}  // namespace d2f::sim

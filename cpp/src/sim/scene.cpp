// Scene files: YAML (yaml-cpp) → checked plain structs. Every error names the field by its path.

#include <d2f/sim/scene.hpp>

#include "internal.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>

namespace d2f::sim {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::invalid_argument("scene field '" + path + "': " + what);
}

std::string show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  YAML::Emitter e;
  e << YAML::Flow << n;
  std::string s = e.c_str();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return "\"" + s + "\"";
}

// A YAML node together with its path in the document, for error messages.
struct Field {
  YAML::Node node;
  std::string path;

  bool has(const char* key) const { return node.IsMap() && node[key].IsDefined() && !node[key].IsNull(); }
  Field at(const char* key) const {
    if (!node.IsMap()) fail(path, "expected a mapping, got " + show(node));
    if (!has(key)) fail(join(key), "missing required field");
    return Field{node[key], join(key)};
  }
  Field opt(const char* key) const { return Field{node.IsMap() ? node[key] : YAML::Node(), join(key)}; }
  std::string join(const char* key) const { return path.empty() ? key : path + "." + key; }
  bool defined() const { return node.IsDefined() && !node.IsNull(); }

  // Rejects keys outside `allowed` (a typo must not be silently ignored).
  void only(std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail(path, "expected a mapping, got " + show(node));
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(join(key.c_str()), "unknown field; expected one of: " + list);
      }
    }
  }
  std::vector<Field> items() const {
    if (!node.IsSequence()) fail(path, "expected a list, got " + show(node));
    std::vector<Field> out;
    for (std::size_t i = 0; i < node.size(); ++i) out.push_back(Field{node[i], path + "[" + std::to_string(i) + "]"});
    return out;
  }
  double num() const {
    if (!node.IsScalar()) fail(path, "expected a number, got " + show(node));
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(path, "expected a number, got " + show(node));
    }
    if (!std::isfinite(v)) fail(path, "expected a finite number, got " + show(node));
    return v;
  }
  double num(double lo, double hi, const char* what) const {
    const double v = num();
    if (!(v >= lo && v <= hi)) fail(path, std::string("expected ") + what + ", got " + show(node));
    return v;
  }
  int integer(int lo, int hi) const {
    const double v = num();
    if (v != std::floor(v) || v < lo || v > hi)
      fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + show(node));
    return static_cast<int>(v);
  }
  bool boolean() const {
    try {
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      fail(path, "expected true or false, got " + show(node));
    }
  }
  std::string str() const {
    if (!node.IsScalar()) fail(path, "expected a string, got " + show(node));
    return node.as<std::string>();
  }
  Eigen::VectorXd vec(int n) const {
    if (!node.IsSequence() || static_cast<int>(node.size()) != n)
      fail(path, "expected a list of " + std::to_string(n) + " numbers, got " + show(node));
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = Field{node[i], path + "[" + std::to_string(i) + "]"}.num();
    return v;
  }
  Eigen::Vector2d range() const {
    Eigen::Vector2d r = vec(2);
    if (r[0] > r[1]) fail(path, "expected a range [low, high] with low <= high, got " + show(node));
    return r;
  }
  Eigen::MatrixXd mat(int rows, int cols) const {
    if (!node.IsSequence() || static_cast<int>(node.size()) != rows)
      fail(path, "expected " + std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers, got " + show(node));
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) m.row(r) = Field{node[r], path + "[" + std::to_string(r) + "]"}.vec(cols).transpose();
    return m;
  }
};

double positive(const Field& f, const char* what = "a positive number") {
  const double v = f.num();
  if (!(v > 0.0)) fail(f.path, std::string("expected ") + what + ", got " + show(f.node));
  return v;
}

Pose parse_pose(const Field& f) {
  f.only({"xyz", "rpy"});
  const Eigen::Vector3d xyz = f.has("xyz") ? Eigen::Vector3d(f.at("xyz").vec(3)) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rpy = f.has("rpy") ? Eigen::Vector3d(f.at("rpy").vec(3)) : Eigen::Vector3d::Zero();
  return pose_from_xyz_rpy(xyz, rpy);
}

Pose opt_pose(const Field& parent, const char* key) {
  return parent.has(key) ? parse_pose(parent.at(key)) : Pose::Identity();
}

struct Context {
  fs::path base_dir;
  SceneOptions options;
};

std::string resolve(const Context& ctx, const std::string& file) {
  fs::path p(file);
  if (p.is_relative()) p = ctx.base_dir / p;
  return p.lexically_normal().string();
}

void append_bowl(const Field& f, std::vector<Shape>& out);

void parse_shape(const Field& f, const Context& ctx, std::vector<Shape>& out) {
  const std::string type = f.at("type").str();
  Shape s;
  if (type == "box") {
    f.only({"type", "size", "pose"});
    s.type = ShapeType::kBox;
    s.size = f.at("size").vec(3);
    if ((s.size.array() <= 0).any()) fail(f.path + ".size", "expected three positive extents, got " + show(f.at("size").node));
  } else if (type == "cylinder" || type == "capsule") {
    f.only({"type", "radius", "length", "pose"});
    s.type = type == "cylinder" ? ShapeType::kCylinder : ShapeType::kCapsule;
    s.radius = positive(f.at("radius"));
    s.length = positive(f.at("length"));
  } else if (type == "sphere") {
    f.only({"type", "radius", "pose"});
    s.type = ShapeType::kSphere;
    s.radius = positive(f.at("radius"));
  } else if (type == "mesh") {
    f.only({"type", "file", "scale", "pose"});
    s.type = ShapeType::kMesh;
    s.mesh_file = resolve(ctx, f.at("file").str());
    if (!fs::is_regular_file(s.mesh_file)) fail(f.path + ".file", "mesh file \"" + s.mesh_file + "\" does not exist");
    if (f.has("scale")) {
      s.mesh_scale = f.at("scale").vec(3);
      if ((s.mesh_scale.array() <= 0).any()) fail(f.path + ".scale", "expected three positive factors");
    }
    try {
      detail::load_obj(s.mesh_file, s.mesh_scale);  // read it now, so a bad file is reported with its field
    } catch (const std::invalid_argument& e) {
      fail(f.path + ".file", e.what());
    }
  } else if (type == "bowl") {
    append_bowl(f, out);
    return;
  } else {
    fail(f.path + ".type", "unknown shape \"" + type + "\"; expected box, cylinder, sphere, capsule, mesh or bowl");
  }
  s.pose = opt_pose(f, "pose");
  out.push_back(s);
}

// A concave bowl as a compound of convex pieces: a bottom disc and a ring of slanted wall plates.
void append_bowl(const Field& f, std::vector<Shape>& out) {
  f.only({"type", "radius", "height", "thickness", "segments", "flare", "pose"});
  const double radius = positive(f.at("radius"));  // inner radius at the bottom
  const double height = positive(f.at("height"));
  const double thickness = f.has("thickness") ? positive(f.at("thickness")) : 0.006;
  const int segments = f.has("segments") ? f.at("segments").integer(6, 64) : 16;
  const double flare = f.has("flare") ? f.at("flare").num(0.0, 1.0, "a flare angle in [0, 1] rad") : 0.3;
  const Pose base = opt_pose(f, "pose");
  Shape bottom;
  bottom.type = ShapeType::kCylinder;
  bottom.radius = radius + thickness;
  bottom.length = thickness;
  bottom.pose = base * pose_from_xyz_rpy(Eigen::Vector3d(0, 0, thickness / 2), Eigen::Vector3d::Zero());
  out.push_back(bottom);
  const double slant = height / std::cos(flare);
  const double mid_r = radius + thickness / 2 + 0.5 * slant * std::sin(flare);
  const double top_r = radius + thickness + slant * std::sin(flare);
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    Shape wall;
    wall.type = ShapeType::kBox;
    wall.size = Eigen::Vector3d(thickness, 2.0 * top_r * std::tan(M_PI / segments) * 1.02, slant);
    // Wall frame: rotate to the azimuth, tilt outwards by the flare about the tangent.
    wall.pose = base * pose_from_xyz_rpy(Eigen::Vector3d(mid_r * std::cos(a), mid_r * std::sin(a), thickness + height / 2),
                                         Eigen::Vector3d::Zero());
    Eigen::Matrix3d R = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(flare, Eigen::Vector3d::UnitY())).toRotationMatrix();
    wall.pose.block<3, 3>(0, 0) = base.block<3, 3>(0, 0) * R;
    out.push_back(wall);
  }
}

std::vector<Shape> parse_shapes(const Field& f, const Context& ctx) {
  std::vector<Shape> shapes;
  for (const Field& s : f.items()) parse_shape(s, ctx, shapes);
  if (shapes.empty()) fail(f.path, "expected at least one shape");
  return shapes;
}

Eigen::Vector3d colour(const Field& f) {
  Eigen::Vector3d c = f.vec(3);
  if ((c.array() < 0).any() || (c.array() > 1).any()) fail(f.path, "expected RGB values in [0, 1], got " + show(f.node));
  return c;
}

Material parse_material(const Field& f) {
  Material m;
  if (!f.defined()) return m;
  f.only({"friction", "rolling_friction", "spinning_friction", "restitution", "pattern", "color", "color2", "texture_scale",
          "texture_seed"});
  if (f.has("friction")) m.friction = f.at("friction").num(0.0, 10.0, "a friction coefficient in [0, 10]");
  if (f.has("rolling_friction")) m.rolling_friction = f.at("rolling_friction").num(0.0, 1.0, "a value in [0, 1]");
  if (f.has("spinning_friction")) m.spinning_friction = f.at("spinning_friction").num(0.0, 1.0, "a value in [0, 1]");
  if (f.has("restitution")) m.restitution = f.at("restitution").num(0.0, 1.0, "a restitution in [0, 1]");
  if (f.has("pattern")) {
    const std::string p = f.at("pattern").str();
    if (p == "solid") m.pattern = TexturePattern::kSolid;
    else if (p == "checker") m.pattern = TexturePattern::kChecker;
    else if (p == "noise") m.pattern = TexturePattern::kNoise;
    else if (p == "wood") m.pattern = TexturePattern::kWood;
    else fail(f.path + ".pattern", "unknown pattern \"" + p + "\"; expected solid, checker, noise or wood");
  }
  if (f.has("color")) m.color = colour(f.at("color"));
  if (f.has("color2")) m.color2 = colour(f.at("color2"));
  if (f.has("texture_scale")) m.texture_scale = positive(f.at("texture_scale"));
  if (f.has("texture_seed")) m.texture_seed = static_cast<std::uint32_t>(f.at("texture_seed").integer(0, 1 << 30));
  return m;
}

Randomization parse_random(const Field& f) {
  Randomization r;
  if (!f.defined()) return r;
  f.only({"x", "y", "z", "yaw", "arc"});
  if (f.has("x")) r.x = f.at("x").range();
  if (f.has("y")) r.y = f.at("y").range();
  if (f.has("z")) r.z = f.at("z").range();
  if (f.has("yaw")) r.yaw = f.at("yaw").range();
  if (f.has("arc")) {
    const Field a = f.at("arc");
    a.only({"center", "radius", "angle"});
    r.arc = true;
    r.arc_center = a.at("center").vec(2);
    r.arc_radius = a.at("radius").range();
    if (r.arc_radius[0] <= 0) fail(a.path + ".radius", "expected positive radii");
    r.arc_angle = a.at("angle").range();
  }
  return r;
}

Body parse_body(const Field& f, const Context& ctx) {
  f.only({"name", "static", "mass", "shapes", "material", "pose", "random"});
  Body b;
  b.name = f.at("name").str();
  b.is_static = f.has("static") && f.at("static").boolean();
  if (!b.is_static) b.mass = positive(f.at("mass"), "a positive mass [kg] (or static: true)");
  else if (f.has("mass")) fail(f.path + ".mass", "a static body has no mass; remove it or set static: false");
  b.shapes = parse_shapes(f.at("shapes"), ctx);
  b.material = parse_material(f.opt("material"));
  b.pose = opt_pose(f, "pose");
  b.random = parse_random(f.opt("random"));
  return b;
}

Cloth parse_cloth(const Field& f) {
  f.only({"name", "size", "resolution", "mass", "stretch_stiffness", "bending_stiffness", "damping", "friction", "thickness",
          "material", "pose", "random", "ignore"});
  Cloth c;
  c.name = f.at("name").str();
  if (f.has("size")) {
    c.size = f.at("size").vec(2);
    if (!(c.size.minCoeff() > 0.0 && c.size.maxCoeff() <= 10.0)) fail(f.path + ".size", "expected extents in (0, 10] m");
  }
  if (f.has("resolution")) {
    const Field r = f.at("resolution");
    if (!r.node.IsSequence() || r.node.size() != 2) fail(r.path, "expected two node counts [nx, ny], got " + show(r.node));
    c.resolution_x = Field{r.node[0], r.path + "[0]"}.integer(2, 200);
    c.resolution_y = Field{r.node[1], r.path + "[1]"}.integer(2, 200);
  }
  if (f.has("mass")) c.mass = positive(f.at("mass"), "a positive mass [kg]");
  if (f.has("stretch_stiffness")) c.stretch_stiffness = f.at("stretch_stiffness").num(1e-3, 1e6, "a stiffness in [1e-3, 1e6] N/m");
  if (f.has("bending_stiffness")) c.bending_stiffness = f.at("bending_stiffness").num(0.0, 1e6, "a stiffness in [0, 1e6] N/m");
  if (f.has("damping")) c.damping = f.at("damping").num(0.0, 1e3, "a damping in [0, 1e3] N s/m");
  if (f.has("friction")) c.friction = f.at("friction").num(0.0, 10.0, "a friction in [0, 10]");
  if (f.has("thickness")) c.thickness = f.at("thickness").num(1e-4, 0.1, "a half-thickness in [1e-4, 0.1] m");
  c.material = parse_material(f.opt("material"));
  c.pose = opt_pose(f, "pose");
  c.random = parse_random(f.opt("random"));
  if (f.has("ignore"))
    for (const Field& i : f.at("ignore").items()) c.ignore.push_back(i.str());
  return c;
}

Joint parse_joint(const Field& f) {
  f.only({"type", "axis", "origin", "lower", "upper", "damping", "friction", "spring_stiffness", "spring_rest", "initial",
          "latch"});
  Joint j;
  const std::string type = f.at("type").str();
  if (type == "revolute") j.type = JointType::kRevolute;
  else if (type == "prismatic") j.type = JointType::kPrismatic;
  else fail(f.path + ".type", "unknown joint type \"" + type + "\"; expected revolute or prismatic");
  Eigen::Vector3d axis = f.at("axis").vec(3);
  if (axis.norm() < 1e-9) fail(f.path + ".axis", "expected a non-zero axis");
  j.axis = axis.normalized();
  j.origin = opt_pose(f, "origin");
  j.lower = f.at("lower").num();
  j.upper = f.at("upper").num();
  if (!(j.lower < j.upper)) fail(f.path + ".upper", "expected upper > lower, got lower " + std::to_string(j.lower) + ", upper " + std::to_string(j.upper));
  if (f.has("damping")) j.damping = f.at("damping").num(0.0, 1e4, "a non-negative damping");
  if (f.has("friction")) j.friction = f.at("friction").num(0.0, 1e4, "a non-negative friction");
  if (f.has("spring_stiffness")) j.spring_stiffness = f.at("spring_stiffness").num(0.0, 1e5, "a non-negative stiffness");
  if (f.has("spring_rest")) j.spring_rest = f.at("spring_rest").num();
  if (f.has("initial")) {
    const Field init = f.at("initial");
    if (init.node.IsSequence()) {
      j.initial_range = init.range();
      if (j.initial_range[0] < j.lower || j.initial_range[1] > j.upper) fail(init.path, "expected a range within [lower, upper]");
      j.initial = j.initial_range[0];
    } else {
      j.initial = init.num();
      if (j.initial < j.lower || j.initial > j.upper) fail(init.path, "expected a value within [lower, upper], got " + show(init.node));
    }
  } else {
    j.initial = std::clamp(0.0, j.lower, j.upper);
  }
  if (f.has("latch")) {
    const Field l = f.at("latch");
    l.only({"joint", "threshold", "torque"});
    j.latch_joint = l.at("joint").str();
    j.latch_threshold = positive(l.at("threshold"));
    j.latch_torque = positive(l.at("torque"));
  }
  return j;
}

Articulation parse_articulation(const Field& f, const Context& ctx) {
  f.only({"name", "fixed_base", "base", "links", "pose", "random"});
  Articulation a;
  a.name = f.at("name").str();
  if (f.has("fixed_base")) a.fixed_base = f.at("fixed_base").boolean();
  const Field base = f.at("base");
  base.only({"mass", "shapes", "material"});
  a.base_mass = base.has("mass") ? positive(base.at("mass")) : 1.0;
  a.base_shapes = parse_shapes(base.at("shapes"), ctx);
  a.base_material = parse_material(base.opt("material"));
  std::set<std::string> names{"base"};
  for (const Field& lf : f.at("links").items()) {
    lf.only({"name", "parent", "joint", "mass", "shapes", "material"});
    Link l;
    l.name = lf.at("name").str();
    if (!names.insert(l.name).second) fail(lf.path + ".name", "duplicate link name \"" + l.name + "\"");
    l.parent = lf.has("parent") ? lf.at("parent").str() : "base";
    if (!names.count(l.parent) || l.parent == l.name)
      fail(lf.path + ".parent", "unknown parent \"" + l.parent + "\"; expected \"base\" or an earlier link");
    l.joint = parse_joint(lf.at("joint"));
    l.mass = positive(lf.at("mass"));
    l.shapes = parse_shapes(lf.at("shapes"), ctx);
    l.material = parse_material(lf.opt("material"));
    a.links.push_back(l);
  }
  for (std::size_t i = 0; i < a.links.size(); ++i) {
    const std::string& latch = a.links[i].joint.latch_joint;
    if (!latch.empty() && (!names.count(latch) || latch == "base" || latch == a.links[i].name))
      fail(f.path + ".links[" + std::to_string(i) + "].joint.latch.joint", "unknown joint \"" + latch + "\"; expected another link's name");
  }
  a.pose = opt_pose(f, "pose");
  a.random = parse_random(f.opt("random"));
  return a;
}

Camera parse_camera(const Field& f, int index) {
  f.only({"name", "width", "height", "K", "fov_y", "T_robot_cam", "look_at", "near", "far"});
  Camera c;
  c.name = f.has("name") ? f.at("name").str() : "camera" + std::to_string(index);
  c.width = f.at("width").integer(1, 8192);
  c.height = f.at("height").integer(1, 8192);
  if (f.has("K") == f.has("fov_y")) fail(f.path + ".K", "give exactly one of K (3x3) or fov_y [rad]");
  if (f.has("K")) {
    c.K = f.at("K").mat(3, 3);
    if (!(c.K(0, 0) > 0 && c.K(1, 1) > 0) || c.K(2, 2) != 1.0 || c.K(1, 0) != 0 || c.K(2, 0) != 0 || c.K(2, 1) != 0)
      fail(f.path + ".K", "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0");
  } else {
    const double fov = f.at("fov_y").num(1e-3, 3.1, "a vertical field of view in (0, 3.1) rad");
    const double fy = 0.5 * c.height / std::tan(fov / 2);
    c.K << fy, 0, 0.5 * c.width - 0.5, 0, fy, 0.5 * c.height - 0.5, 0, 0, 1;
  }
  if (f.has("T_robot_cam") == f.has("look_at")) fail(f.path + ".T_robot_cam", "give exactly one of T_robot_cam (4x4) or look_at");
  if (f.has("T_robot_cam")) {
    c.T_robot_cam = f.at("T_robot_cam").mat(4, 4);
    const Eigen::Matrix3d R = c.T_robot_cam.block<3, 3>(0, 0);
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
        (c.T_robot_cam.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 0)
      fail(f.path + ".T_robot_cam", "expected a rigid 4x4 transform");
  } else {
    const Field la = f.at("look_at");
    la.only({"eye", "target", "up"});
    try {
      c.T_robot_cam = look_at(la.at("eye").vec(3), la.at("target").vec(3),
                              la.has("up") ? Eigen::Vector3d(la.at("up").vec(3)) : Eigen::Vector3d::UnitZ());
    } catch (const std::invalid_argument& e) {
      fail(la.path, e.what());
    }
  }
  if (f.has("near")) c.near = positive(f.at("near"));
  if (f.has("far")) c.far = positive(f.at("far"));
  if (!(c.far > c.near)) fail(f.path + ".far", "expected far > near");
  return c;
}

RobotSpec parse_robot(const Field& f, const Context& ctx) {
  f.only({"model", "urdf", "base_pose", "q", "gripper_width", "finger_friction"});
  RobotSpec r;
  r.present = true;
  if (f.has("model") == f.has("urdf")) fail(f.path + ".model", "give exactly one of model (a robot name) or urdf (a file)");
  if (f.has("model")) {
    const std::string name = f.at("model").str();
    const fs::path dir = ctx.options.robots_dir.empty() ? ctx.base_dir / ".." / "robots" : fs::path(ctx.options.robots_dir);
    r.urdf = (dir / name / (name + ".urdf")).lexically_normal().string();
    if (!fs::is_regular_file(r.urdf)) fail(f.path + ".model", "robot \"" + name + "\" not found (looked for " + r.urdf + ")");
  } else {
    r.urdf = resolve(ctx, f.at("urdf").str());
    if (!fs::is_regular_file(r.urdf)) fail(f.path + ".urdf", "URDF file \"" + r.urdf + "\" does not exist");
  }
  r.base_pose = opt_pose(f, "base_pose");
  r.q = f.has("q") ? f.at("q").vec(7) : (Eigen::VectorXd(7) << 0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4).finished();
  if (f.has("gripper_width")) r.gripper_width = f.at("gripper_width").num(0.0, 0.08, "a width in [0, 0.08] m");
  if (f.has("finger_friction")) r.finger_friction = f.at("finger_friction").num(0.0, 10.0, "a friction in [0, 10]");
  return r;
}

TaskSpec parse_task(const Field& f) {
  f.only({"type", "object", "container", "joint", "goal", "position_tolerance", "angle_tolerance", "threshold",
          "container_radius", "container_height"});
  TaskSpec t;
  const std::string type = f.at("type").str();
  if (type == "push_t") {
    t.type = TaskType::kPushT;
    t.object = f.at("object").str();
    t.goal = parse_pose(f.at("goal"));
    if (f.has("position_tolerance")) t.position_tolerance = positive(f.at("position_tolerance"));
    if (f.has("angle_tolerance")) t.angle_tolerance = positive(f.at("angle_tolerance"));
  } else if (type == "bread_in_bowl") {
    t.type = TaskType::kBreadInBowl;
    t.object = f.at("object").str();
    t.container = f.at("container").str();
    t.container_radius = positive(f.at("container_radius"));
    t.container_height = positive(f.at("container_height"));
  } else if (type == "cover_bowl") {
    // paper, Tasks "Cover Bowl": the scarf covers at least 25 % of the top of the bowl.
    t.type = TaskType::kCoverBowl;
    t.object = f.at("object").str();
    t.container = f.at("container").str();
    t.container_radius = positive(f.at("container_radius"));
    t.threshold = 0.25;
    if (f.has("threshold")) t.threshold = f.at("threshold").num(1e-6, 1.0, "a covered fraction in (0, 1]");
  } else if (type == "open_oven" || type == "open_drawer" || type == "open_door" || type == "open_cabinet") {
    t.type = type == "open_oven"     ? TaskType::kOpenOven
             : type == "open_drawer" ? TaskType::kOpenDrawer
             : type == "open_door"   ? TaskType::kOpenDoor
                                     : TaskType::kOpenCabinet;
    t.object = f.at("object").str();
    t.joint = f.at("joint").str();
    // paper, Experiments "Tasks": oven ≥ 60°, drawer ≥ 90 % of its travel, door ≥ 17°; the side-hinged
    // cabinet door (issue 28) as the oven's door, ≥ 60°.
    t.threshold = t.type == TaskType::kOpenDrawer ? 0.9 : t.type == TaskType::kOpenDoor ? 17.0 * M_PI / 180 : 60.0 * M_PI / 180;
    if (f.has("threshold")) t.threshold = positive(f.at("threshold"));
  } else {
    fail(f.path + ".type", "unknown task \"" + type + "\"; expected push_t, bread_in_bowl, cover_bowl, open_oven, open_drawer, open_door or open_cabinet");
  }
  return t;
}

Scene parse_root(const YAML::Node& root, const Context& ctx) {
  const Field f{root, ""};
  if (!root.IsMap()) fail("(document)", "expected a mapping at the top level, got " + show(root));
  f.only({"name", "physics", "bodies", "articulations", "cloths", "robot", "pusher", "cameras", "task"});
  Scene s;
  s.name = f.at("name").str();
  if (f.has("physics")) {
    const Field p = f.at("physics");
    p.only({"timestep", "gravity", "solver_iterations"});
    if (p.has("timestep")) s.physics.timestep = p.at("timestep").num(1e-5, 0.05, "a timestep in [1e-5, 0.05] s");
    if (p.has("gravity")) s.physics.gravity = p.at("gravity").vec(3);
    if (p.has("solver_iterations")) s.physics.solver_iterations = p.at("solver_iterations").integer(1, 1000);
  }
  std::set<std::string> names;
  auto unique = [&](const std::string& name, const std::string& path) {
    if (name.empty() || name.find('/') != std::string::npos) fail(path, "expected a non-empty name without '/', got \"" + name + "\"");
    if (name == "robot" || name == "pusher") fail(path, "\"" + name + "\" is reserved");
    if (!names.insert(name).second) fail(path, "duplicate name \"" + name + "\"");
  };
  if (f.has("bodies")) {
    for (const Field& b : f.at("bodies").items()) {
      s.bodies.push_back(parse_body(b, ctx));
      unique(s.bodies.back().name, b.path + ".name");
    }
  }
  if (f.has("articulations")) {
    for (const Field& a : f.at("articulations").items()) {
      s.articulations.push_back(parse_articulation(a, ctx));
      unique(s.articulations.back().name, a.path + ".name");
    }
  }
  if (f.has("cloths")) {
    for (const Field& c : f.at("cloths").items()) {
      s.cloths.push_back(parse_cloth(c));
      unique(s.cloths.back().name, c.path + ".name");
      for (std::size_t i = 0; i < s.cloths.back().ignore.size(); ++i) {
        const std::string& n = s.cloths.back().ignore[i];
        if (std::none_of(s.bodies.begin(), s.bodies.end(), [&](const Body& b) { return b.name == n; }))
          fail(c.path + ".ignore[" + std::to_string(i) + "]", "no body named \"" + n + "\"");
      }
    }
  }
  if (f.has("robot")) s.robot = parse_robot(f.at("robot"), ctx);
  if (f.has("pusher")) {
    const Field p = f.at("pusher");
    p.only({"body", "radius", "length", "height", "speed", "material"});
    s.pusher.present = true;
    if (p.has("body")) {
      const std::string body = p.at("body").str();
      if (body != "cylinder" && body != "robot") fail(p.path + ".body", "unknown pusher body \"" + body + "\"; expected cylinder or robot");
      s.pusher.use_robot = body == "robot";
      if (s.pusher.use_robot && !s.robot.present) fail(p.path + ".body", "a robot pusher needs a 'robot:' section");
    }
    if (p.has("radius")) s.pusher.radius = positive(p.at("radius"));
    if (p.has("length")) s.pusher.length = positive(p.at("length"));
    if (p.has("height")) s.pusher.height = p.at("height").num();
    if (p.has("speed")) s.pusher.speed = positive(p.at("speed"));
    s.pusher.material = parse_material(p.opt("material"));
  }
  if (f.has("cameras")) {
    int i = 0;
    std::set<std::string> cams;
    for (const Field& c : f.at("cameras").items()) {
      s.cameras.push_back(parse_camera(c, i++));
      if (!cams.insert(s.cameras.back().name).second) fail(c.path + ".name", "duplicate camera \"" + s.cameras.back().name + "\"");
    }
  }
  if (f.has("task")) {
    s.task = parse_task(f.at("task"));
    const Field t = f.at("task");
    const bool on_body = s.task.type == TaskType::kPushT || s.task.type == TaskType::kBreadInBowl;
    if (s.task.type == TaskType::kCoverBowl) {
      if (std::none_of(s.cloths.begin(), s.cloths.end(), [&](const Cloth& c) { return c.name == s.task.object; }))
        fail(t.path + ".object", "no cloth named \"" + s.task.object + "\"");
      if (std::none_of(s.bodies.begin(), s.bodies.end(), [&](const Body& b) { return b.name == s.task.container; }))
        fail(t.path + ".container", "no body named \"" + s.task.container + "\"");
      return s;
    }
    auto find_body = [&](const std::string& n) {
      return std::any_of(s.bodies.begin(), s.bodies.end(), [&](const Body& b) { return b.name == n && !b.is_static; });
    };
    if (on_body) {
      if (!find_body(s.task.object)) fail(t.path + ".object", "no movable body named \"" + s.task.object + "\"");
      if (s.task.type == TaskType::kBreadInBowl && !find_body(s.task.container))
        fail(t.path + ".container", "no movable body named \"" + s.task.container + "\"");
    } else {
      auto a = std::find_if(s.articulations.begin(), s.articulations.end(), [&](const Articulation& x) { return x.name == s.task.object; });
      if (a == s.articulations.end()) fail(t.path + ".object", "no articulation named \"" + s.task.object + "\"");
      if (std::none_of(a->links.begin(), a->links.end(), [&](const Link& l) { return l.name == s.task.joint; }))
        fail(t.path + ".joint", "articulation \"" + a->name + "\" has no joint (link) named \"" + s.task.joint + "\"");
    }
  }
  return s;
}

// Uniform draw in [lo, hi] from a 64-bit generator: portable (no std:: distribution).
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(const Eigen::Vector2d& r) { return r[0] + (r[1] - r[0]) * (static_cast<double>(next() >> 11) * 0x1.0p-53); }
};

Pose randomize(const Pose& pose, const Randomization& r, SplitMix& rng) {
  // Draw every range, used or not, so adding one range does not shift the others' draws.
  const double dx = rng.uniform(r.x), dy = rng.uniform(r.y), dz = rng.uniform(r.z), dyaw = rng.uniform(r.yaw);
  const double radius = rng.uniform(r.arc ? r.arc_radius : Eigen::Vector2d::Zero().eval());
  const double angle = rng.uniform(r.arc ? r.arc_angle : Eigen::Vector2d::Zero().eval());
  Pose out = pose;
  if (r.arc) {
    const Eigen::Vector2d p = r.arc_center + radius * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    // An object on the arc is authored facing −x (towards a centre on its −x side); rotating it by the
    // arc angle keeps it facing the centre.
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle + dyaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    out.block<3, 3>(0, 0) = R * pose.block<3, 3>(0, 0);
    out.block<3, 1>(0, 3) = Eigen::Vector3d(p.x() + dx, p.y() + dy, pose(2, 3) + dz);
  } else {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    out.block<3, 3>(0, 0) = R * pose.block<3, 3>(0, 0);
    out.block<3, 1>(0, 3) += Eigen::Vector3d(dx, dy, dz);
  }
  return out;
}

}  // namespace

bool Randomization::empty() const {
  return !arc && x[0] == x[1] && y[0] == y[1] && z[0] == z[1] && yaw[0] == yaw[1] && x[0] == 0 && y[0] == 0 && z[0] == 0 &&
         yaw[0] == 0;
}

Pose pose_from_xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Pose T = Pose::Identity();
  T.block<3, 3>(0, 0) = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
  T.block<3, 1>(0, 3) = xyz;
  return T;
}

Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d fwd = target - eye;
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite() || fwd.norm() < 1e-9)
    throw std::invalid_argument("look_at: expected finite eye and target at different points");
  const Eigen::Vector3d z = fwd.normalized();
  Eigen::Vector3d x = z.cross(up);  // OpenCV: x right, y down, z forward
  if (x.norm() < 1e-6) throw std::invalid_argument("look_at: 'up' is parallel to the viewing direction");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Pose T = Pose::Identity();
  T.block<3, 1>(0, 0) = x;
  T.block<3, 1>(0, 1) = y;
  T.block<3, 1>(0, 2) = z;
  T.block<3, 1>(0, 3) = eye;
  return T;
}

namespace {

std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void check_length(double v, const std::string& where, const char* what) {
  if (!(v > 0.0) || !(v <= kMaxSceneLength)) {
    throw std::invalid_argument(where + ": " + what + " " + number(v) + " m must lie in (0, " + number(kMaxSceneLength) + "] m");
  }
}

void check_position(const Pose& pose, const std::string& where) {
  if (!pose.allFinite()) throw std::invalid_argument(where + ": the pose is not finite");
  const double far = pose.block<3, 1>(0, 3).cwiseAbs().maxCoeff();
  if (far > kMaxScenePosition) {
    throw std::invalid_argument(where + ": the pose's translation " + number(far) + " m is beyond " +
                                number(kMaxScenePosition) + " m");
  }
}

void check_mass(double m, const std::string& where) {
  if (!(m >= kMinSceneMass && m <= kMaxSceneMass)) {
    throw std::invalid_argument(where + ": mass " + number(m) + " kg must lie in [" + number(kMinSceneMass) + ", " +
                                number(kMaxSceneMass) + "] kg");
  }
}

void check_range(double v, double lo, double hi, const std::string& where, const char* what) {
  if (!(v >= lo && v <= hi)) {
    throw std::invalid_argument(where + ": " + what + " " + number(v) + " must lie in [" + number(lo) + ", " + number(hi) + "]");
  }
}

void check_material(const Material& m, const std::string& owner) {
  check_range(m.texture_scale, 1e-4, 1e4, owner, "texture_scale [m]");
  check_range(m.friction, 0.0, 1e3, owner, "friction");
  check_range(m.rolling_friction, 0.0, 1e3, owner, "rolling_friction");
  check_range(m.spinning_friction, 0.0, 1e3, owner, "spinning_friction");
  check_range(m.restitution, 0.0, 1.0, owner, "restitution");
}

// Joint dynamics beyond these make Bullet's solver produce NaN within a few steps.
void check_joint(const Joint& j, const std::string& where) {
  const double travel = j.type == JointType::kRevolute ? 1e3 : kMaxSceneLength;
  check_range(j.lower, -travel, travel, where, "lower limit");
  check_range(j.upper, -travel, travel, where, "upper limit");
  check_range(j.initial, -travel, travel, where, "initial position");
  check_range(j.spring_rest, -travel, travel, where, "spring_rest");
  check_range(j.damping, 0.0, 1e6, where, "damping");
  check_range(j.friction, 0.0, 1e6, where, "friction");
  check_range(j.spring_stiffness, 0.0, 1e6, where, "spring_stiffness");
  check_range(j.latch_torque, 0.0, 1e6, where, "latch_torque");
  if (!j.axis.allFinite() || j.axis.norm() < 1e-9) throw std::invalid_argument(where + ": the joint axis must be finite and non-zero");
}

void check_shapes(const std::vector<Shape>& shapes, const std::string& owner) {
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const Shape& s = shapes[i];
    const std::string where = owner + " shape " + std::to_string(i);
    switch (s.type) {
      case ShapeType::kBox:
        for (int c = 0; c < 3; ++c) check_length(s.size[c], where, "box size");
        break;
      case ShapeType::kCylinder:
      case ShapeType::kCapsule:
        check_length(s.radius, where, "radius");
        check_length(s.length, where, "length");
        break;
      case ShapeType::kSphere:
        check_length(s.radius, where, "radius");
        break;
      case ShapeType::kMesh:
        for (int c = 0; c < 3; ++c) {
          if (!(s.mesh_scale[c] > 0.0) || !(s.mesh_scale[c] <= 1e3)) {
            throw std::invalid_argument(where + ": mesh scale " + number(s.mesh_scale[c]) + " must lie in (0, 1000]");
          }
        }
        break;
    }
    check_position(s.pose, where);
  }
}

}  // namespace

void check_scene(const Scene& scene) {
  if (!(scene.physics.timestep > 0.0 && scene.physics.timestep <= 0.1)) {
    throw std::invalid_argument("scene physics timestep " + number(scene.physics.timestep) + " s must lie in (0, 0.1] s");
  }
  if (!scene.physics.gravity.allFinite() || scene.physics.gravity.norm() > 1e3) {
    throw std::invalid_argument("scene physics gravity must be finite with |g| <= 1000 m/s^2");
  }
  for (const Body& b : scene.bodies) {
    const std::string where = "body '" + b.name + "'";
    if (!b.is_static) check_mass(b.mass, where);
    check_shapes(b.shapes, where);
    check_material(b.material, where);
    check_position(b.pose, where);
  }
  for (const Articulation& a : scene.articulations) {
    const std::string where = "articulation '" + a.name + "'";
    if (!a.fixed_base) check_mass(a.base_mass, where + " base");
    check_shapes(a.base_shapes, where + " base");
    check_material(a.base_material, where + " base");
    check_position(a.pose, where);
    for (const Link& l : a.links) {
      check_mass(l.mass, where + " link '" + l.name + "'");
      check_shapes(l.shapes, where + " link '" + l.name + "'");
      check_material(l.material, where + " link '" + l.name + "'");
      check_position(l.joint.origin, where + " link '" + l.name + "' joint origin");
      check_joint(l.joint, where + " link '" + l.name + "' joint");
    }
  }
  for (const Cloth& c : scene.cloths) {
    const std::string where = "cloth '" + c.name + "'";
    check_mass(c.mass, where);
    check_material(c.material, where);
    check_position(c.pose, where);
    if (c.resolution_x < 2 || c.resolution_y < 2 || c.resolution_x > 200 || c.resolution_y > 200 || !c.size.allFinite() ||
        !(c.size.minCoeff() > 0.0 && c.size.maxCoeff() <= kMaxSceneLength))
      throw std::invalid_argument(where + ": expected 2..200 nodes per side and extents in (0, " + number(kMaxSceneLength) + "] m");
    if (!(c.stretch_stiffness > 0 && c.stretch_stiffness <= 1e6 && c.bending_stiffness >= 0 && c.bending_stiffness <= 1e6 &&
          c.damping >= 0 && c.damping <= 1e3 && c.friction >= 0 && c.friction <= 1e3 && c.thickness > 0 && c.thickness <= 0.1))
      throw std::invalid_argument(where + ": stiffness, damping, friction or thickness out of range");
  }
  if (scene.robot.present) {
    check_position(scene.robot.base_pose, "robot base");
    if (!scene.robot.q.allFinite() || (scene.robot.q.size() > 0 && scene.robot.q.cwiseAbs().maxCoeff() > 1e3)) {
      throw std::invalid_argument("robot q must be finite with |q| <= 1000 rad");
    }
  }
}

Scene parse_scene(const std::string& yaml, const std::string& base_dir, const SceneOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("scene is not valid YAML: ") + e.what());
  }
  Scene scene = parse_root(root, Context{fs::path(base_dir), options});
  check_scene(scene);
  return scene;
}

Scene load_scene_file(const std::string& path, const SceneOptions& options) {
  if (!fs::is_regular_file(path)) throw std::invalid_argument("scene file \"" + path + "\" does not exist");
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("scene file \"" + path + "\" cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    Scene s = parse_scene(ss.str(), fs::absolute(path).parent_path().string(), options);
    s.source = fs::absolute(path).string();
    return s;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

Scene sample_scene(const Scene& scene, std::uint64_t seed) {
  Scene s = scene;
  SplitMix rng{seed * 0x2545F4914F6CDD1Dull + 0x1234567ull};
  for (Body& b : s.bodies) {
    b.pose = randomize(b.pose, b.random, rng);
    b.random = Randomization{};
  }
  for (Articulation& a : s.articulations) {
    a.pose = randomize(a.pose, a.random, rng);
    a.random = Randomization{};
    for (Link& l : a.links) {
      if (std::isfinite(l.joint.initial_range[0])) l.joint.initial = rng.uniform(l.joint.initial_range);
      l.joint.initial_range.setConstant(std::nan(""));
    }
  }
  for (Cloth& c : s.cloths) {  // after the others: a cloth added to a scene does not shift their draws
    c.pose = randomize(c.pose, c.random, rng);
    c.random = Randomization{};
  }
  return s;
}

}  // namespace d2f::sim

// World: the scene built in Bullet (double precision). Rigid objects are btRigidBody compounds in
// their principal-axis frame; articulated objects and the robot are btMultiBody trees whose link
// frames are their principal-axis (COM) frames; every query converts back to the authored frames.
// Debian's *-float64 Bullet libraries are built with double precision; the headers must agree.
#ifndef BT_USE_DOUBLE_PRECISION
#define BT_USE_DOUBLE_PRECISION 1
#endif

#include <d2f/core/check.hpp>
#include <d2f/core/error.hpp>
#include <d2f/kin/robot_model.hpp>
#include <d2f/sim/world.hpp>

#include "../kin/urdf_checks.hpp"
#include "internal.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <urdf_parser/urdf_parser.h>
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMassSpringForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

namespace d2f::sim {

using detail::RenderItem;

namespace {

constexpr double kMargin = 0.001;  // collision margin [m]; Bullet's 4 cm default would round small objects

[[noreturn]] void invalid(const std::string& m) { throw std::invalid_argument(m); }

btTransform to_bt(const Pose& T) {
  btMatrix3x3 R(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2));
  return btTransform(R, btVector3(T(0, 3), T(1, 3), T(2, 3)));
}

Pose from_bt(const btTransform& t) {
  Pose T = Pose::Identity();
  const btMatrix3x3& R = t.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T(r, c) = R[r][c];
  T(0, 3) = t.getOrigin().x();
  T(1, 3) = t.getOrigin().y();
  T(2, 3) = t.getOrigin().z();
  return T;
}

btVector3 to_bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d from_bt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

Pose inverse(const Pose& T) {
  Pose I = Pose::Identity();
  I.block<3, 3>(0, 0) = T.block<3, 3>(0, 0).transpose();
  I.block<3, 1>(0, 3) = -I.block<3, 3>(0, 0) * T.block<3, 1>(0, 3);
  return I;
}

void check_pose(const Pose& T, const char* name) {
  if (!T.allFinite()) invalid(std::string(name) + " must be finite");
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    invalid(std::string(name) + " must be a rigid transform (orthonormal rotation)");
}

// Mass properties: total mass, centre of mass and inertia tensor about it, in one frame.
struct MassProps {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  void add(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& I) {
    if (m <= 0) return;
    const double M = mass + m;
    const Eigen::Vector3d C = (mass * com + m * c) / M;
    auto shift = [](double mm, const Eigen::Vector3d& d) {
      return (mm * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose())).eval();
    };
    inertia = inertia + shift(mass, com - C) + I + shift(m, c - C);
    mass = M;
    com = C;
  }
  // Principal frame (rotation with det +1, origin at the COM) and the diagonal inertia.
  std::pair<Pose, Eigen::Vector3d> principal() const {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
    Eigen::Matrix3d R = es.eigenvectors();
    if (R.determinant() < 0) R.col(2) = -R.col(2);
    Pose P = Pose::Identity();
    P.block<3, 3>(0, 0) = R;
    P.block<3, 1>(0, 3) = com;
    Eigen::Vector3d d = es.eigenvalues().cwiseMax(1e-7);
    return {P, d};
  }
};

// Inertia of a primitive of mass m about its own centre, in its own frame.
Eigen::Matrix3d primitive_inertia(const Shape& s, double m) {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  switch (s.type) {
    case ShapeType::kBox: {
      const Eigen::Vector3d q = s.size.cwiseProduct(s.size);
      d << q.y() + q.z(), q.x() + q.z(), q.x() + q.y();
      d *= m / 12.0;
      break;
    }
    case ShapeType::kCylinder:
    case ShapeType::kCapsule: {
      const double r2 = s.radius * s.radius, l = s.length + (s.type == ShapeType::kCapsule ? 2 * s.radius : 0.0);
      d << m * (3 * r2 + l * l) / 12, m * (3 * r2 + l * l) / 12, m * r2 / 2;
      break;
    }
    case ShapeType::kSphere:
      d.setConstant(0.4 * m * s.radius * s.radius);
      break;
    case ShapeType::kMesh: {
      const auto parts = detail::load_obj(s.mesh_file, s.mesh_scale);
      Eigen::Vector3f lo = parts.mesh.vertices[0], hi = lo;
      for (const auto& p : parts.mesh.vertices) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
      const Eigen::Vector3d e = (hi - lo).cast<double>(), q = e.cwiseProduct(e);
      d << q.y() + q.z(), q.x() + q.z(), q.x() + q.y();
      d *= m / 12.0;
      break;
    }
  }
  return d.asDiagonal();
}

MassProps shapes_mass(const std::vector<Shape>& shapes, double mass) {
  double volume = 0;
  for (const auto& s : shapes) volume += detail::shape_volume(s);
  MassProps mp;
  for (const auto& s : shapes) {
    const double m = mass * detail::shape_volume(s) / volume;
    const Eigen::Matrix3d R = s.pose.block<3, 3>(0, 0);
    Eigen::Vector3d c = s.pose.block<3, 1>(0, 3);
    if (s.type == ShapeType::kMesh) {
      const auto parts = detail::load_obj(s.mesh_file, s.mesh_scale);
      Eigen::Vector3f lo = parts.mesh.vertices[0], hi = lo;
      for (const auto& p : parts.mesh.vertices) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
      c += R * (0.5 * (lo + hi)).cast<double>();
    }
    mp.add(m, c, R * primitive_inertia(s, m) * R.transpose());
  }
  return mp;
}

}  // namespace

struct World::Impl {
  // A thing with a pose: a rigid body or a multibody link (their Bullet frames are COM frames).
  struct Part {
    btCollisionObject* object = nullptr;  // null for a multibody link without shapes
    btMultiBody* mb = nullptr;
    int link = -1;                        // multibody link (−1 base) when mb is set
    Pose T_bullet_authored = Pose::Identity();
  };
  struct JointCtl {
    Joint spec;
    int link = 0;
    btMultiBodyJointMotor* friction = nullptr;
    btMultiBodyJointMotor* latch = nullptr;
    int latch_link = -1;
  };
  struct MultiBodyObj {
    std::string name;
    std::unique_ptr<btMultiBody> mb;
    std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  // [0] base, [i+1] link i (may be null)
    std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
    std::vector<int> part;  // part index of [0] base, [i+1] link i
    std::vector<std::string> link_names;  // of the links (not the base)
    std::vector<JointCtl> joints;
    Pose T_world_base = Pose::Identity();
  };
  struct Robot {
    MultiBodyObj body;
    std::vector<int> arm;      // multibody link index of each arm joint
    std::vector<int> fingers;  // the two finger links
    std::vector<btMultiBodyJointMotor*> arm_motor, finger_motor;
    Eigen::VectorXd effort;    // per multibody link
    std::map<std::string, std::pair<int, Pose>> links;  // URDF link → (multibody link, T_link-authored)
    Eigen::VectorXd q_target, qd_target;
    Eigen::VectorXd arm_lower, arm_upper;
    double kp = 0.3, kd = 1.0;
    bool finger_force_mode = false;
    double finger_target = 0.04, finger_force = 0.0;
    // Torque control of the arm (set_robot_torques): the motors let go, tau is applied each step on
    // top of gravity compensation, as a Franka's torque interface does.
    bool torque_mode = false;
    Eigen::VectorXd tau;
    std::unique_ptr<kin::RobotModel> kinematics;  // base → panda_grasptarget, for the robot push
  };

  // A cloth (paper, Tasks "Cover Bowl"): a btSoftBody patch, recreated with every Bullet world (its
  // node and face trees then depend only on the state, so a restored state continues bit for bit).
  struct ClothObj {
    Cloth spec;
    std::unique_ptr<btSoftBody> body;
    std::unique_ptr<btDeformableMassSpringForce> springs;
    std::unique_ptr<btDeformableGravityForce> gravity;
    int part = -1, item = -1;
    int nodes = 0;
    double node_im = 0.0;                   // inverse mass of a free node [1/kg]
    std::vector<double> x, v, local;        // (nodes×3) state carried across a rebuild
    std::vector<char> anchored, pinned;     // per node: held by the finger (pinch) / by the drag's handle
    std::unique_ptr<btSphereShape> handle_shape;
    std::unique_ptr<btRigidBody> handle;    // the scripted hand's kinematic handle (no contacts)
    Eigen::Vector3d handle_at = Eigen::Vector3d::Zero();
  };

  Scene scene;
  double time = 0.0;
  int steps = 0;

  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btDeformableBodySolver> deformable_solver;  // with cloths only
  btSoftBodyWorldInfo soft_info;                             // the cloths' (outlives each Bullet world)
  std::vector<ClothObj> cloths;

  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> rigid;  // scene bodies, in order
  std::vector<int> rigid_part;
  std::vector<MultiBodyObj> arts;
  std::unique_ptr<Robot> robot;
  std::unique_ptr<btRigidBody> pusher;
  int pusher_part = -1;
  bool pusher_parked = true;

  std::vector<Part> parts;
  std::vector<RenderItem> items;
  std::vector<std::string> labels{""};
  std::map<std::string, int> seg_ids;
  std::vector<bool> hidden;       // the parked pusher
  std::vector<bool> user_hidden;  // set_visible
  mutable std::vector<bool> hidden_now;
  mutable std::vector<Pose> part_poses;
  mutable detail::Rasterizer raster;

  struct PendingForce {
    int part;
    Eigen::Vector3d force, point;
  };
  std::vector<PendingForce> pending;

  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;

  // FNV-1a over the structure that fixes the state layout: labels, articulations' links, robot, pusher.
  mutable std::uint64_t layout_hash = 0;
  void check_state_values(const std::vector<double>& v) const;
  std::uint64_t layout() const {
    if (layout_hash != 0) return layout_hash;
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&h](const std::string& str) {
      for (unsigned char c : str) h = (h ^ c) * 1099511628211ull;
      h = (h ^ 0xffu) * 1099511628211ull;  // separator
    };
    for (const auto& l : labels) mix(l);
    mix(std::to_string(rigid.size()));
    for (const auto& a : arts) {
      mix(a.name);
      for (const auto& l : a.link_names) mix(l);
    }
    for (const auto& c : cloths) mix(c.spec.name + ":" + std::to_string(c.nodes));
    mix(robot ? "robot" : "-");
    mix(pusher ? "pusher" : "-");
    layout_hash = h == 0 ? 1 : h;
    return layout_hash;
  }

  ~Impl() {
    world.reset();  // before the objects' broadphase and dispatcher go
    for (auto& c : cloths) c.body.reset();
    deformable_solver.reset();
    broadphase.reset();
  }
  // (handles are destroyed after the world, as members of the cloths)

  // ---- construction helpers

  btCollisionShape* own(btCollisionShape* s) {
    shapes.emplace_back(s);
    return s;
  }

  // A compound of the shapes, with children placed relative to `T_auth_frame` (the Bullet frame).
  btCompoundShape* make_compound(const std::vector<Shape>& list, const Pose& T_auth_frame) {
    auto* compound = static_cast<btCompoundShape*>(own(new btCompoundShape(true, static_cast<int>(list.size()))));
    const Pose T_frame_auth = inverse(T_auth_frame);
    for (const Shape& s : list) {
      const btTransform T = to_bt(Pose(T_frame_auth * s.pose));
      switch (s.type) {
        case ShapeType::kBox: {
          auto* b = new btBoxShape(to_bt(Eigen::Vector3d(s.size / 2)));
          b->setMargin(std::min(kMargin, 0.2 * s.size.minCoeff()));
          compound->addChildShape(T, own(b));
          break;
        }
        case ShapeType::kCylinder: {
          auto* c = new btCylinderShapeZ(btVector3(s.radius, s.radius, s.length / 2));
          c->setMargin(std::min(kMargin, 0.2 * std::min(s.radius, s.length)));
          compound->addChildShape(T, own(c));
          break;
        }
        case ShapeType::kSphere:
          compound->addChildShape(T, own(new btSphereShape(s.radius)));
          break;
        case ShapeType::kCapsule:
          compound->addChildShape(T, own(new btCapsuleShapeZ(s.radius, s.length)));
          break;
        case ShapeType::kMesh: {
          for (const auto& hull : detail::load_obj(s.mesh_file, s.mesh_scale).hulls) {
            auto* h = new btConvexHullShape();
            for (const auto& p : hull) h->addPoint(to_bt(p), false);
            h->recalcLocalAabb();
            h->setMargin(kMargin);
            compound->addChildShape(T, own(h));
          }
          break;
        }
      }
    }
    return compound;
  }

  int add_part(const Part& p, const std::string& label, const std::vector<Shape>& list, const Material& mat) {
    parts.push_back(p);
    const int index = static_cast<int>(parts.size()) - 1;
    const int id = static_cast<int>(labels.size());
    labels.push_back(label);
    seg_ids[label] = id;
    RenderItem item;
    item.part = index;
    item.material = mat;
    item.seg_id = id;
    for (const Shape& s : list) item.mesh.append(detail::tessellate(s), s.pose);
    if (!item.mesh.triangles.empty()) items.push_back(std::move(item));
    return index;
  }

  static void apply_material(btCollisionObject* o, const Material& m) {
    o->setFriction(m.friction);
    o->setRollingFriction(m.rolling_friction);
    o->setSpinningFriction(m.spinning_friction);
    o->setRestitution(m.restitution);
    o->setActivationState(DISABLE_DEACTIVATION);
  }

  void build_body(const Body& b) {
    Pose P = Pose::Identity();
    Eigen::Vector3d inertia = Eigen::Vector3d::Zero();
    if (!b.is_static) std::tie(P, inertia) = shapes_mass(b.shapes, b.mass).principal();
    btCompoundShape* shape = make_compound(b.shapes, P);
    btRigidBody::btRigidBodyConstructionInfo info(b.is_static ? 0.0 : b.mass, nullptr, shape, to_bt(inertia));
    info.m_startWorldTransform = to_bt(Pose(b.pose * P));
    auto body = std::make_unique<btRigidBody>(info);
    apply_material(body.get(), b.material);
    Part part;
    part.object = body.get();
    part.T_bullet_authored = inverse(P);
    rigid_part.push_back(add_part(part, b.name, b.shapes, b.material));
    rigid.push_back(std::move(body));
  }

  // One link of a multibody under construction (authored frames).
  struct LinkBuild {
    std::string name;
    int parent = -1;  // −1: base
    bool revolute = true;
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // in the authored child frame
    Pose T_parent_child = Pose::Identity();            // authored frames at q = 0
    MassProps mass;
    std::vector<Shape> shapes;
    Material material;
  };

  void build_multibody(MultiBodyObj& obj, const std::string& label, const LinkBuild& base, bool fixed_base,
                       const std::vector<LinkBuild>& links, const Pose& T_world_base) {
    const int n = static_cast<int>(links.size());
    auto [Pb, Ib] = base.mass.principal();
    obj.mb = std::make_unique<btMultiBody>(n, base.mass.mass, to_bt(Ib), fixed_base, false);
    obj.mb->setBaseWorldTransform(to_bt(Pose(T_world_base * Pb)));
    obj.T_world_base = T_world_base;
    std::vector<Pose> T_auth(n), P(n);  // authored frames in the base-authored frame at q = 0, COM offsets
    std::vector<Pose> C(n);             // COM frames in the base-authored frame
    for (int i = 0; i < n; ++i) {
      const LinkBuild& l = links[i];
      const Pose T_parent = l.parent < 0 ? Pose(Pose::Identity()) : T_auth[l.parent];
      const Pose C_parent = l.parent < 0 ? Pb : C[l.parent];
      T_auth[i] = T_parent * l.T_parent_child;
      Eigen::Vector3d inertia;
      std::tie(P[i], inertia) = l.mass.principal();
      C[i] = T_auth[i] * P[i];
      const Eigen::Matrix3d R_this_parent = C[i].block<3, 3>(0, 0).transpose() * C_parent.block<3, 3>(0, 0);
      const Eigen::Quaterniond q(R_this_parent);
      const btQuaternion rot(q.x(), q.y(), q.z(), q.w());
      const Eigen::Vector3d axis = P[i].block<3, 3>(0, 0).transpose() * l.axis;
      const Eigen::Vector3d pivot = T_auth[i].block<3, 1>(0, 3);
      const Eigen::Vector3d parent_com_to_pivot = C_parent.block<3, 3>(0, 0).transpose() * (pivot - C_parent.block<3, 1>(0, 3));
      const Eigen::Vector3d pivot_to_com = P[i].block<3, 3>(0, 0).transpose() * P[i].block<3, 1>(0, 3);
      if (l.revolute)
        obj.mb->setupRevolute(i, l.mass.mass, to_bt(inertia), l.parent, rot, to_bt(axis), to_bt(parent_com_to_pivot), to_bt(pivot_to_com), true);
      else
        obj.mb->setupPrismatic(i, l.mass.mass, to_bt(inertia), l.parent, rot, to_bt(axis), to_bt(parent_com_to_pivot), to_bt(pivot_to_com), true);
    }
    obj.mb->finalizeMultiDof();
    obj.mb->setHasSelfCollision(false);
    obj.mb->setLinearDamping(0.0);
    obj.mb->setAngularDamping(0.0);
    obj.mb->setCanSleep(false);
    // Colliders and parts.
    auto collider = [&](int link, const std::vector<Shape>& list, const Pose& Pcom, const Material& mat, const std::string& name) {
      Part part;
      part.mb = obj.mb.get();
      part.link = link;
      part.T_bullet_authored = inverse(Pcom);
      std::unique_ptr<btMultiBodyLinkCollider> col;
      if (!list.empty()) {
        col = std::make_unique<btMultiBodyLinkCollider>(obj.mb.get(), link);
        col->setCollisionShape(make_compound(list, Pcom));
        apply_material(col.get(), mat);
        part.object = col.get();
        if (link < 0) obj.mb->setBaseCollider(col.get());
        else obj.mb->getLink(link).m_collider = col.get();
      }
      obj.part.push_back(add_part(part, label + "/" + name, list, mat));
      obj.colliders.push_back(std::move(col));
    };
    collider(-1, base.shapes, Pb, base.material, base.name);
    for (int i = 0; i < n; ++i) {
      collider(i, links[i].shapes, P[i], links[i].material, links[i].name);
      obj.link_names.push_back(links[i].name);
    }
    update_kinematics(*obj.mb);
  }

  void update_kinematics(btMultiBody& mb) {
    mb.forwardKinematics(scratch_q, scratch_m);
    mb.updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  }

  void build_articulation(const Articulation& a) {
    MultiBodyObj obj;
    obj.name = a.name;
    LinkBuild base;
    base.name = "base";
    base.shapes = a.base_shapes;
    base.material = a.base_material;
    base.mass = shapes_mass(a.base_shapes, a.base_mass);
    std::vector<LinkBuild> links;
    std::map<std::string, int> index{{"base", -1}};
    for (std::size_t i = 0; i < a.links.size(); ++i) {
      const Link& l = a.links[i];
      LinkBuild lb;
      lb.name = l.name;
      lb.parent = index.at(l.parent);
      lb.revolute = l.joint.type == JointType::kRevolute;
      lb.axis = l.joint.axis;
      lb.T_parent_child = l.joint.origin;
      lb.mass = shapes_mass(l.shapes, l.mass);
      lb.shapes = l.shapes;
      lb.material = l.material;
      links.push_back(lb);
      index[l.name] = static_cast<int>(i);
    }
    build_multibody(obj, a.name, base, a.fixed_base, links, a.pose);
    const double dt = scene.physics.timestep;
    for (std::size_t i = 0; i < a.links.size(); ++i) {
      const Joint& j = a.links[i].joint;
      JointCtl ctl;
      ctl.spec = j;
      ctl.link = static_cast<int>(i);
      obj.mb->setJointPos(ctl.link, j.initial);
      obj.constraints.emplace_back(new btMultiBodyJointLimitConstraint(obj.mb.get(), ctl.link, j.lower, j.upper));
      if (j.friction > 0) {
        ctl.friction = new btMultiBodyJointMotor(obj.mb.get(), ctl.link, 0.0, j.friction * dt);
        obj.constraints.emplace_back(ctl.friction);
      }
      if (!j.latch_joint.empty()) {
        ctl.latch = new btMultiBodyJointMotor(obj.mb.get(), ctl.link, 0.0, j.latch_torque * dt);
        ctl.latch_link = index.at(j.latch_joint);
        obj.constraints.emplace_back(ctl.latch);
      }
      obj.joints.push_back(ctl);
    }
    update_kinematics(*obj.mb);
    arts.push_back(std::move(obj));
  }

  void build_robot(const RobotSpec& spec);
  void build_pusher(const PusherSpec& spec) {
    Shape s;
    s.type = ShapeType::kCylinder;
    s.radius = spec.radius;
    s.length = spec.length;
    btCompoundShape* shape = make_compound({s}, Pose::Identity());
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape);
    info.m_startWorldTransform = to_bt(park_pose());
    pusher = std::make_unique<btRigidBody>(info);
    pusher->setCollisionFlags(pusher->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    apply_material(pusher.get(), spec.material);
    Part part;
    part.object = pusher.get();
    pusher_part = add_part(part, "pusher", {s}, spec.material);
  }
  // A cloth's part and render item; its nodes start as the patch at the sampled pose, at rest.
  void build_cloth(const Cloth& c) {
    ClothObj obj;
    obj.spec = c;
    obj.nodes = c.resolution_x * c.resolution_y;
    obj.node_im = obj.nodes / c.mass;
    obj.x.resize(3 * obj.nodes);
    obj.v.assign(3 * obj.nodes, 0.0);
    obj.local.assign(3 * obj.nodes, 0.0);
    obj.anchored.assign(obj.nodes, 0);
    obj.pinned.assign(obj.nodes, 0);
    RenderItem item;
    for (int j = 0; j < c.resolution_y; ++j)
      for (int i = 0; i < c.resolution_x; ++i) {
        // CreatePatch's node order: index i + j * resolution_x, from corner00 along x, then y
        const Eigen::Vector3d rest(c.size.x() * (static_cast<double>(i) / (c.resolution_x - 1) - 0.5),
                                   c.size.y() * (static_cast<double>(j) / (c.resolution_y - 1) - 0.5), 0.0);
        const Eigen::Vector3d p = c.pose.block<3, 3>(0, 0) * rest + c.pose.block<3, 1>(0, 3);
        const int n = i + j * c.resolution_x;
        for (int k = 0; k < 3; ++k) obj.x[3 * n + k] = p[k];
        item.mesh.vertices.push_back(p.cast<float>());
        item.mesh.texcoords.push_back(rest.cast<float>());
      }
    Part part;  // no object: the cloth's vertices are in the world frame
    obj.part = add_part(part, c.name, {}, c.material);
    item.part = obj.part;
    item.material = c.material;
    item.seg_id = seg_ids[c.name];
    cloths.push_back(std::move(obj));
    pending_cloth_items.push_back(std::move(item));
  }
  std::vector<RenderItem> pending_cloth_items;  // moved into `items` once the faces are known

  // A fresh soft body for the cloth holding its carried state (x, v, anchors, pins).
  void make_soft_body(ClothObj& c) {
    const Cloth& s = c.spec;
    const Eigen::Vector3d hx(s.size.x() / 2, 0, 0), hy(0, s.size.y() / 2, 0);
    auto corner = [&](double sx, double sy) { return to_bt(Eigen::Vector3d(s.pose.block<3, 3>(0, 0) * (sx * hx + sy * hy) + s.pose.block<3, 1>(0, 3))); };
    // Faces with alternating diagonals (gendiags), structural + shear springs.
    c.body.reset(btSoftBodyHelpers::CreatePatch(soft_info, corner(-1, -1), corner(1, -1), corner(-1, 1), corner(1, 1), s.resolution_x,
                                                s.resolution_y, 0, true));
    btSoftBody& b = *c.body;
    D2F_DEMAND(b.m_nodes.size() == c.nodes, "cloth: CreatePatch made an unexpected number of nodes");
    b.getCollisionShape()->setMargin(s.thickness);
    b.generateBendingConstraints(2);  // springs between nodes two apart: the bending springs
    b.m_cfg.kDF = s.friction;
    b.m_cfg.kKHR = 1;
    b.m_cfg.kCHR = 1;
    b.m_cfg.kDP = 0.0;
    // nodes (SDF of each convex child) and faces (GJK) against rigid bodies and multibody links
    b.m_cfg.collisions = btSoftBody::fCollision::SDF_RD | btSoftBody::fCollision::SDF_RDN | btSoftBody::fCollision::SDF_RDF;
    b.setSelfCollision(false);
    b.setActivationState(DISABLE_DEACTIVATION);
    for (int n = 0; n < c.nodes; ++n) {
      btSoftBody::Node& node = b.m_nodes[n];
      node.m_x = btVector3(c.x[3 * n], c.x[3 * n + 1], c.x[3 * n + 2]);
      node.m_q = node.m_x;
      node.m_v = btVector3(c.v[3 * n], c.v[3 * n + 1], c.v[3 * n + 2]);
      node.m_vn = node.m_v;
      node.m_im = c.node_im;
    }
    b.updateNormals();
    b.updateBounds();
    b.updateNodeTree(false, false);
    b.updateFaceTree(false, false);
    // Not with the robot (it holds the cloth by the pinch's anchors) nor the ignored bodies.
    if (robot)
      for (auto& col : robot->body.colliders)
        if (col) b.setIgnoreCollisionCheck(col.get(), true);
    for (const auto& name : s.ignore)
      for (std::size_t i = 0; i < scene.bodies.size(); ++i)
        if (scene.bodies[i].name == name) b.setIgnoreCollisionCheck(rigid[i].get(), true);
    if (!c.handle) {
      c.handle_shape = std::make_unique<btSphereShape>(0.001);
      btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, c.handle_shape.get());
      c.handle = std::make_unique<btRigidBody>(info);
      c.handle->setCollisionFlags(c.handle->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT |
                                  btCollisionObject::CF_NO_CONTACT_RESPONSE);
      c.handle->setActivationState(DISABLE_DEACTIVATION);
    }
    btTransform th;
    th.setIdentity();
    th.setOrigin(to_bt(c.handle_at));
    c.handle->setWorldTransform(th);
    c.handle->setInterpolationWorldTransform(th);
    c.handle->setLinearVelocity(btVector3(0, 0, 0));
    c.handle->setInterpolationLinearVelocity(btVector3(0, 0, 0));
    c.springs = std::make_unique<btDeformableMassSpringForce>(s.stretch_stiffness, s.damping, true, s.bending_stiffness);
    c.gravity = std::make_unique<btDeformableGravityForce>(to_bt(scene.physics.gravity));
  }

  // Anchors the cloth's marked nodes to the left finger at their carried body-frame points.
  void apply_anchors(ClothObj& c) {
    btMultiBodyLinkCollider* finger = robot ? robot->body.colliders[robot->fingers[0] + 1].get() : nullptr;
    for (int n = 0; n < c.nodes; ++n) {
      if (c.pinned[n]) {
        c.body->appendDeformableAnchor(n, c.handle.get());
      } else if (c.anchored[n] && finger) {
        c.body->appendDeformableAnchor(n, finger);
      } else {
        continue;
      }
      c.body->m_deformableAnchors[c.body->m_deformableAnchors.size() - 1].m_local =
          btVector3(c.local[3 * n], c.local[3 * n + 1], c.local[3 * n + 2]);
    }
  }

  // The soft bodies' state into the carried buffers (before a rebuild or a save).
  void carry_cloths() {
    for (auto& c : cloths) {
      if (!c.body) continue;
      for (int n = 0; n < c.nodes; ++n) {
        const btSoftBody::Node& node = c.body->m_nodes[n];
        for (int k = 0; k < 3; ++k) {
          c.x[3 * n + k] = node.m_x[k];
          c.v[3 * n + k] = node.m_v[k];
        }
      }
      for (int a = 0; a < c.body->m_deformableAnchors.size(); ++a) {
        const auto& anchor = c.body->m_deformableAnchors[a];
        const int n = static_cast<int>(anchor.m_node - &c.body->m_nodes[0]);
        for (int k = 0; k < 3; ++k) c.local[3 * n + k] = anchor.m_local[k];
      }
    }
  }

  Pose park_pose() const {
    Pose T = Pose::Identity();
    T(2, 3) = -50.0;
    return T;
  }

  // (Re)creates the Bullet world and adds every object in a fixed order: construction and
  // restore_state take the same path, so a restored state continues exactly like a fresh one.
  void rebuild_world() {
    carry_cloths();
    world.reset();
    for (auto& c : cloths) c.body.reset();
    deformable_solver.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
    config.reset();
    if (cloths.empty()) {
      config = std::make_unique<btDefaultCollisionConfiguration>();
      dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
      broadphase = std::make_unique<btDbvtBroadphase>();
      solver = std::make_unique<btMultiBodyConstraintSolver>();
      world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
    } else {
      // Bullet's deformable world: cloth and multibodies in one solve (mass-spring, implicit Euler).
      config = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>();
      dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
      broadphase = std::make_unique<btDbvtBroadphase>();
      deformable_solver = std::make_unique<btDeformableBodySolver>();
      auto* s = new btDeformableMultiBodyConstraintSolver();
      s->setDeformableSolver(deformable_solver.get());
      solver.reset(s);
      auto* dw = new btDeformableMultiBodyDynamicsWorld(dispatcher.get(), broadphase.get(), s, config.get(), deformable_solver.get());
      world.reset(dw);
      // Explicit (symplectic) integration of the springs: Bullet 3.24's implicit solve moves no node
      // without its projection, and with it a cloth held by one corner explodes (docs/notes/2026-12-15-cover-bowl.md).
      dw->setImplicit(false);
      dw->setUseProjection(false);
      dw->setLineSearch(false);
      dw->getSolverInfo().m_deformable_erp = 0.1;
      dw->getSolverInfo().m_deformable_maxErrorReduction = 0.1;
      soft_info = btSoftBodyWorldInfo();
      soft_info.m_dispatcher = dispatcher.get();
      soft_info.m_broadphase = broadphase.get();
      soft_info.m_gravity = to_bt(scene.physics.gravity);
      soft_info.m_sparsesdf.Initialize();
      soft_info.m_sparsesdf.setDefaultVoxelsz(0.005);  // 5 mm cells: the bowl's 6 mm walls are resolved
      soft_info.m_sparsesdf.Reset();
    }
    world->setGravity(to_bt(scene.physics.gravity));
    world->getSolverInfo().m_numIterations = scene.physics.solver_iterations;
    const int kStatic = btBroadphaseProxy::StaticFilter, kAll = btBroadphaseProxy::AllFilter,
              kDefault = btBroadphaseProxy::DefaultFilter;
    for (auto& b : rigid) {
      const bool dynamic = b->getInvMass() > 0;
      world->addRigidBody(b.get(), dynamic ? kDefault : kStatic, dynamic ? kAll : kAll ^ kStatic);
    }
    auto add_mb = [&](MultiBodyObj& o) {
      world->addMultiBody(o.mb.get());
      for (std::size_t i = 0; i < o.colliders.size(); ++i) {
        if (!o.colliders[i]) continue;
        const bool fixed = i == 0 && o.mb->hasFixedBase();
        world->addCollisionObject(o.colliders[i].get(), fixed ? kStatic : kDefault, fixed ? kAll ^ kStatic : kAll);
      }
      for (auto& c : o.constraints) world->addMultiBodyConstraint(c.get());
    };
    for (auto& a : arts) add_mb(a);
    if (robot) add_mb(robot->body);
    if (pusher) world->addRigidBody(pusher.get(), kStatic, kAll ^ kStatic);
    for (auto& c : cloths) {
      make_soft_body(c);
      auto* dw = static_cast<btDeformableMultiBodyDynamicsWorld*>(world.get());
      dw->addSoftBody(c.body.get(), kDefault, kAll);
      dw->addRigidBody(c.handle.get(), 0, 0);  // collides with nothing
      dw->addForce(c.body.get(), c.springs.get());
      dw->addForce(c.body.get(), c.gravity.get());
      apply_anchors(c);
    }
  }

  // ---- stepping

  void pre_step() {
    const double dt = scene.physics.timestep;
    for (auto& a : arts) {
      a.mb->clearForcesAndTorques();
      for (auto& j : a.joints) {
        const double q = a.mb->getJointPos(j.link), qd = a.mb->getJointVel(j.link);
        const double tau = -j.spec.damping * qd - j.spec.spring_stiffness * (q - j.spec.spring_rest);
        if (tau != 0.0) a.mb->addJointTorque(j.link, tau);
        if (j.latch) {
          const double handle = a.mb->getJointPos(j.latch_link);
          const bool latched = std::abs(handle) < j.spec.latch_threshold && q < j.spec.lower + 0.02;
          j.latch->setMaxAppliedImpulse(latched ? j.spec.latch_torque * dt : 0.0);
          j.latch->setVelocityTarget(0.0, 1.0);
        }
      }
    }
    if (robot) {
      Robot& r = *robot;
      r.body.mb->clearForcesAndTorques();
      if (r.torque_mode) {
        for (std::size_t i = 0; i < r.arm.size(); ++i) {
          r.arm_motor[i]->setMaxAppliedImpulse(0.0);
          const double limit = r.effort[r.arm[i]];
          r.body.mb->addJointTorque(r.arm[i], std::clamp(r.tau[static_cast<Eigen::Index>(i)], -limit, limit));
        }
        // gravity compensation: each link's weight cancelled at its centre of mass (Bullet's own
        // gravity is applied there too, in the step that follows)
        const btVector3 g = to_bt(scene.physics.gravity);
        for (int l = 0; l < r.body.mb->getNumLinks(); ++l) r.body.mb->addLinkForce(l, -g * r.body.mb->getLinkMass(l));
      } else {
        for (std::size_t i = 0; i < r.arm.size(); ++i) {
          r.arm_motor[i]->setMaxAppliedImpulse(r.effort[r.arm[i]] * dt);
          r.arm_motor[i]->setPositionTarget(r.q_target[static_cast<Eigen::Index>(i)], r.kp);
          r.arm_motor[i]->setVelocityTarget(r.qd_target[static_cast<Eigen::Index>(i)], r.kd);
        }
      }
      // The second finger mimics the first (URDF <mimic>, the hand's rack and pinion): it holds the
      // first's position with up to its URDF effort, so a grasped object cannot slide between them.
      btMultiBodyJointMotor* lead = r.finger_motor[0];
      btMultiBodyJointMotor* follow = r.finger_motor[1];
      if (r.finger_force_mode) {
        // Closing: drive towards fully closed, the motor's force capped at the grasp force.
        lead->setPositionTarget(0.0, 0.05);
        lead->setMaxAppliedImpulse(r.finger_force * dt);
      } else {
        lead->setPositionTarget(r.finger_target, 0.2);
        lead->setMaxAppliedImpulse(r.effort[r.fingers[0]] * dt);
      }
      lead->setVelocityTarget(0.0, 1.0);
      follow->setPositionTarget(r.body.mb->getJointPos(r.fingers[0]), 0.5);
      follow->setVelocityTarget(r.body.mb->getJointVel(r.fingers[0]), 1.0);
      follow->setMaxAppliedImpulse(r.effort[r.fingers[1]] * dt);
    }
    for (const auto& f : pending) {
      const Part& p = parts[f.part];
      if (p.mb) {
        const Eigen::Vector3d com = from_bt(p.mb->localPosToWorld(p.link, btVector3(0, 0, 0)));
        const btVector3 torque = to_bt(Eigen::Vector3d((f.point - com).cross(f.force)));
        if (p.link < 0) {
          p.mb->addBaseForce(to_bt(f.force));
          p.mb->addBaseTorque(torque);
        } else {
          p.mb->addLinkForce(p.link, to_bt(f.force));
          p.mb->addLinkTorque(p.link, torque);
        }
      } else if (auto* rb = btRigidBody::upcast(p.object)) {
        rb->applyForce(to_bt(f.force), to_bt(f.point) - rb->getWorldTransform().getOrigin());
      }
    }
    pending.clear();
  }

  // Hard joint limits for the scene's articulations. Bullet's btMultiBodyJointLimitConstraint is a soft
  // row: once a joint is deeper past its limit than the solver's split-impulse threshold (0.04) the
  // multibody solver drops its positional term (m_rhsPenetration is ignored), and a light link pushed by
  // a robot's motors (Open Door's 0.3 kg lever under an 87 N m arm) is then driven through the limit
  // (1.9 rad and, with Spot, a full turn on a 1.57 rad lever). So a joint more than kLimitSlack past a
  // limit is put back at limit + kLimitSlack with its outward velocity removed; within the slack the
  // constraint's own positional term pulls it back, so ordinary contact with a limit is unchanged.
  static constexpr double kLimitSlack = 0.02;  // [rad] or [m]
  void enforce_limits() {
    for (auto& a : arts) {
      bool moved = false;
      for (const auto& j : a.joints) {
        const double q = a.mb->getJointPos(j.link), qd = a.mb->getJointVel(j.link);
        if (q > j.spec.upper + kLimitSlack) {
          a.mb->setJointPos(j.link, j.spec.upper + kLimitSlack);
          if (qd > 0) a.mb->setJointVel(j.link, 0.0);
          moved = true;
        } else if (q < j.spec.lower - kLimitSlack) {
          a.mb->setJointPos(j.link, j.spec.lower - kLimitSlack);
          if (qd < 0) a.mb->setJointVel(j.link, 0.0);
          moved = true;
        }
      }
      if (moved) update_kinematics(*a.mb);
    }
  }

  void step_once() {
    pre_step();
    world->stepSimulation(scene.physics.timestep, 0, scene.physics.timestep);
    enforce_limits();
    ++steps;
    time = steps * scene.physics.timestep;
  }

  // Moves the kinematic pusher to T for the next step (Bullet derives its velocity from the motion).
  void move_pusher(const Pose& T) {
    pusher->setInterpolationWorldTransform(pusher->getWorldTransform());
    pusher->setWorldTransform(to_bt(T));
  }
  void place_pusher(const Pose& T) {
    pusher->setWorldTransform(to_bt(T));
    pusher->setInterpolationWorldTransform(to_bt(T));
    pusher->setLinearVelocity(btVector3(0, 0, 0));
    pusher->setInterpolationLinearVelocity(btVector3(0, 0, 0));
    world->updateSingleAabb(pusher.get());
  }

  bool state_finite() const {
    for (const auto& b : rigid) {
      const btVector3 p = b->getWorldTransform().getOrigin(), v = b->getLinearVelocity();
      if (!std::isfinite(p.x() + p.y() + p.z() + v.x() + v.y() + v.z()) || v.length() > 50.0) return false;
    }
    auto mb_ok = [](const btMultiBody& mb) {
      for (int i = 0; i < mb.getNumLinks(); ++i)
        if (!std::isfinite(mb.getJointPos(i)) || !std::isfinite(mb.getJointVel(i)) || std::abs(mb.getJointVel(i)) > 100.0) return false;
      const btVector3 p = mb.getBasePos();
      return std::isfinite(p.x() + p.y() + p.z());
    };
    for (const auto& a : arts)
      if (!mb_ok(*a.mb)) return false;
    for (const auto& c : cloths)
      for (int n = 0; n < c.nodes; ++n) {
        const btVector3& x = c.body->m_nodes[n].m_x;
        const btVector3& v = c.body->m_nodes[n].m_v;
        if (!std::isfinite(x.x() + x.y() + x.z() + v.x() + v.y() + v.z()) || v.length() > 50.0) return false;
      }
    return !robot || mb_ok(*robot->body.mb);
  }

  // ---- lookups
  int cloth_index(const std::string& name) const;

  int body_index(const std::string& name) const {
    for (std::size_t i = 0; i < scene.bodies.size(); ++i)
      if (scene.bodies[i].name == name) return static_cast<int>(i);
    std::string list;
    for (const auto& b : scene.bodies) list += (list.empty() ? "" : ", ") + b.name;
    invalid("unknown body \"" + name + "\"; the scene has: " + (list.empty() ? "none" : list));
  }
  int art_index(const std::string& name) const {
    for (std::size_t i = 0; i < arts.size(); ++i)
      if (arts[i].name == name) return static_cast<int>(i);
    std::string list;
    for (const auto& a : arts) list += (list.empty() ? "" : ", ") + a.name;
    invalid("unknown articulation \"" + name + "\"; the scene has: " + (list.empty() ? "none" : list));
  }
  // Link index in an articulation: −1 for "base".
  static int link_index(const MultiBodyObj& o, const std::string& link) {
    if (link == "base" || link.empty()) return -1;
    for (std::size_t i = 0; i < o.link_names.size(); ++i)
      if (o.link_names[i] == link) return static_cast<int>(i);
    std::string list = "base";
    for (const auto& n : o.link_names) list += ", " + n;
    invalid("\"" + o.name + "\" has no link \"" + link + "\"; it has: " + list);
  }
  const Robot& need_robot() const {
    if (!robot) invalid("the scene \"" + scene.name + "\" has no robot");
    return *robot;
  }

  Pose part_pose(int index) const {
    const Part& p = parts[index];
    if (!p.object && !p.mb) return Pose::Identity();  // a cloth: vertices in the world frame
    if (p.object) return from_bt(p.object->getWorldTransform()) * p.T_bullet_authored;
    // A link without a collider: through the chain.
    const btVector3 o = p.mb->localPosToWorld(p.link, btVector3(0, 0, 0));
    const btMatrix3x3 R = p.mb->localFrameToWorld(p.link, btMatrix3x3::getIdentity());
    return from_bt(btTransform(R, o)) * p.T_bullet_authored;
  }
};

// Share of the disk (centre, radius) [m] under the cloth's faces seen from above (z down), on a
// square grid of 2 mm (the disk holds about 1500 samples at an 8 cm radius); only cloth above
// `z_floor` counts.
double covered_fraction(const World::Impl::ClothObj& c, const Eigen::Vector2d& centre, double radius, double z_floor) {
  const double h = std::min(0.002, radius / 10);
  const int m = static_cast<int>(std::ceil(radius / h));
  std::vector<Eigen::Vector2d> samples;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j) {
      const Eigen::Vector2d p = centre + h * Eigen::Vector2d(i + 0.5, j + 0.5);
      if ((p - centre).norm() <= radius) samples.push_back(p);
    }
  std::vector<char> covered(samples.size(), 0);
  const btSoftBody& b = *c.body;
  for (int f = 0; f < b.m_faces.size(); ++f) {
    const btVector3 &a = b.m_faces[f].m_n[0]->m_x, &bb = b.m_faces[f].m_n[1]->m_x, &cc = b.m_faces[f].m_n[2]->m_x;
    const double x0 = std::min({a.x(), bb.x(), cc.x()}), x1 = std::max({a.x(), bb.x(), cc.x()});
    const double y0 = std::min({a.y(), bb.y(), cc.y()}), y1 = std::max({a.y(), bb.y(), cc.y()});
    const double det = (bb.x() - a.x()) * (cc.y() - a.y()) - (cc.x() - a.x()) * (bb.y() - a.y());
    if (std::abs(det) < 1e-14) continue;
    for (std::size_t s = 0; s < samples.size(); ++s) {
      const Eigen::Vector2d& p = samples[s];
      if (covered[s] || p.x() < x0 || p.x() > x1 || p.y() < y0 || p.y() > y1) continue;
      const double u = ((p.x() - a.x()) * (cc.y() - a.y()) - (cc.x() - a.x()) * (p.y() - a.y())) / det;
      const double v = ((bb.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (bb.y() - a.y())) / det;
      if (u < 0 || v < 0 || u + v > 1) continue;
      const double z = a.z() + u * (bb.z() - a.z()) + v * (cc.z() - a.z());
      if (z > z_floor) covered[s] = 1;
    }
  }
  return samples.empty() ? 0.0 : static_cast<double>(std::count(covered.begin(), covered.end(), 1)) / samples.size();
}

// ---- the robot: URDF → btMultiBody, fixed joints merged into their parents

void World::Impl::build_robot(const RobotSpec& spec) {
  std::ifstream in(spec.urdf);
  if (!in) invalid("robot URDF \"" + spec.urdf + "\" cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  urdf::ModelInterfaceSharedPtr model;
  const std::string text = ss.str();
  kin::detail::check_urdf_text(text, "file '" + spec.urdf + "'");
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    invalid("robot URDF \"" + spec.urdf + "\" is malformed: " + e.what());
  }
  if (!model || !model->getRoot()) invalid("robot URDF \"" + spec.urdf + "\" is malformed");
  kin::detail::check_urdf_model(*model, "file '" + spec.urdf + "'");

  auto pose_of = [](const urdf::Pose& p) {
    Pose T = Pose::Identity();
    T.block<3, 3>(0, 0) = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
    T.block<3, 1>(0, 3) = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    return T;
  };
  robot = std::make_unique<Robot>();
  Robot& r = *robot;
  std::vector<LinkBuild> bodies(1);  // [0] the base
  std::vector<double> effort(1, 0.0), lower(1), upper(1), velocity(1, 0.0);
  std::vector<std::string> joint_names(1);
  bodies[0].name = model->getRoot()->name;

  // Adds a URDF link's inertia and collision shapes to body `b` at T_body_link.
  auto merge = [&](const urdf::LinkConstSharedPtr& link, int b, const Pose& T_body_link) {
    r.links[link->name] = {b - 1, T_body_link};
    if (link->inertial && link->inertial->mass > 0) {
      const auto& in = *link->inertial;
      const Pose T = T_body_link * pose_of(in.origin);
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
      bodies[b].mass.add(in.mass, T.block<3, 1>(0, 3), R * I * R.transpose());
    }
    for (const auto& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      Shape s;
      s.pose = T_body_link * pose_of(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto* g = static_cast<const urdf::Box*>(c->geometry.get());
          s.type = ShapeType::kBox;
          s.size = Eigen::Vector3d(g->dim.x, g->dim.y, g->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto* g = static_cast<const urdf::Cylinder*>(c->geometry.get());
          s.type = ShapeType::kCylinder;
          s.radius = g->radius;
          s.length = g->length;
          break;
        }
        case urdf::Geometry::SPHERE:
          s.type = ShapeType::kSphere;
          s.radius = static_cast<const urdf::Sphere*>(c->geometry.get())->radius;
          break;
        default:
          invalid("robot URDF \"" + spec.urdf + "\": link \"" + link->name + "\" has a mesh collision; only box, cylinder and sphere are supported");
      }
      bodies[b].shapes.push_back(s);
    }
  };
  // Depth-first over the tree; fixed joints merge into the current body.
  std::function<void(const urdf::LinkConstSharedPtr&, int, const Pose&)> visit = [&](const urdf::LinkConstSharedPtr& link, int b,
                                                                                      const Pose& T_body_link) {
    merge(link, b, T_body_link);
    for (const auto& j : link->child_joints) {
      const urdf::LinkConstSharedPtr child = model->getLink(j->child_link_name);
      const Pose T_origin = T_body_link * pose_of(j->parent_to_joint_origin_transform);
      if (j->type == urdf::Joint::FIXED) {
        visit(child, b, T_origin);
        continue;
      }
      if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::PRISMATIC && j->type != urdf::Joint::CONTINUOUS)
        invalid("robot URDF: joint \"" + j->name + "\" has an unsupported type (revolute, continuous, prismatic, fixed)");
      LinkBuild lb;
      lb.name = child->name;
      lb.parent = b - 1;
      lb.revolute = j->type != urdf::Joint::PRISMATIC;
      lb.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
      lb.T_parent_child = T_origin;
      lb.material.friction = 0.8;
      lb.material.pattern = TexturePattern::kNoise;
      lb.material.color = Eigen::Vector3d(0.92, 0.92, 0.92);
      lb.material.color2 = Eigen::Vector3d(0.75, 0.75, 0.78);
      bodies.push_back(lb);
      const bool limited = j->limits && j->type != urdf::Joint::CONTINUOUS;
      effort.push_back(j->limits ? j->limits->effort : 100.0);
      velocity.push_back(j->limits && j->limits->velocity > 0 ? j->limits->velocity : 10.0);
      lower.push_back(limited ? j->limits->lower : -1e9);
      upper.push_back(limited ? j->limits->upper : 1e9);
      joint_names.push_back(j->name);
      visit(child, static_cast<int>(bodies.size()) - 1, Pose::Identity());
    }
  };
  visit(model->getRoot(), 0, Pose::Identity());
  for (auto& b : bodies)
    if (b.mass.mass <= 0) b.mass.add(0.01, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-6);

  std::vector<LinkBuild> links(bodies.begin() + 1, bodies.end());
  bodies[0].material = links.empty() ? Material{} : links[0].material;
  build_multibody(r.body, "robot", bodies[0], true, links, spec.base_pose);
  r.body.name = "robot";
  // The finger pads: high friction (Bullet multiplies the two friction coefficients).
  const double dt = scene.physics.timestep;
  r.effort = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(links.size()));
  for (std::size_t i = 0; i < links.size(); ++i) {
    const int li = static_cast<int>(i);
    r.effort[li] = effort[i + 1];
    r.body.constraints.emplace_back(new btMultiBodyJointLimitConstraint(r.body.mb.get(), li, lower[i + 1], upper[i + 1]));
    auto* motor = new btMultiBodyJointMotor(r.body.mb.get(), li, 0.0, effort[i + 1] * dt);
    motor->setRhsClamp(velocity[i + 1]);  // the motor never asks for more than the URDF velocity limit
    r.body.constraints.emplace_back(motor);
    // The gripper: the prismatic joints of leaf links (nothing moves beyond them); every other moving
    // joint belongs to the arm (a planar base's x, y and yaw joints too).
    bool leaf = true;
    for (const auto& other : links) leaf = leaf && other.parent != li;
    if (links[i].revolute || !leaf) {
      r.arm.push_back(li);
      r.arm_motor.push_back(motor);
    } else {
      r.fingers.push_back(li);
      r.finger_motor.push_back(motor);
      if (r.body.colliders[i + 1]) r.body.colliders[i + 1]->setFriction(spec.finger_friction);
    }
  }
  if (r.arm.empty() || r.fingers.size() != 2)
    invalid("robot URDF \"" + spec.urdf + "\": expected arm joints and 2 prismatic finger joints, got " +
            std::to_string(r.arm.size()) + " and " + std::to_string(r.fingers.size()));
  const int n_arm = static_cast<int>(r.arm.size());
  if (spec.q.size() != n_arm)
    invalid("robot.q: expected " + std::to_string(n_arm) + " values, got " + std::to_string(spec.q.size()));
  for (int i = 0; i < n_arm; ++i) {
    if (spec.q[i] < lower[r.arm[i] + 1] - 1e-9 || spec.q[i] > upper[r.arm[i] + 1] + 1e-9)
      invalid("robot.q[" + std::to_string(i) + "] = " + std::to_string(spec.q[i]) + " is outside the joint limits [" +
              std::to_string(lower[r.arm[i] + 1]) + ", " + std::to_string(upper[r.arm[i] + 1]) + "]");
    r.body.mb->setJointPos(r.arm[i], spec.q[i]);
  }
  if (r.links.count("panda_grasptarget"))
    r.kinematics = std::make_unique<kin::RobotModel>(kin::RobotModel::from_urdf_file(spec.urdf, model->getRoot()->name, "panda_grasptarget"));
  r.finger_target = spec.gripper_width / 2;
  for (int f : r.fingers) r.body.mb->setJointPos(f, r.finger_target);
  r.q_target = spec.q;
  r.qd_target = Eigen::VectorXd::Zero(n_arm);
  r.arm_lower.resize(n_arm);
  r.arm_upper.resize(n_arm);
  for (int i = 0; i < n_arm; ++i) {
    r.arm_lower[i] = lower[r.arm[i] + 1];
    r.arm_upper[i] = upper[r.arm[i] + 1];
  }
  update_kinematics(*r.body.mb);
}

// ---- World

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

World World::from_scene(const Scene& scene_template, std::uint64_t seed) {
  check_scene(scene_template);
  auto impl = std::make_unique<Impl>();
  impl->scene = sample_scene(scene_template, seed);
  check_scene(impl->scene);  // the drawn poses too
  Impl& w = *impl;
  for (const Body& b : w.scene.bodies) w.build_body(b);
  for (const Articulation& a : w.scene.articulations) w.build_articulation(a);
  if (w.scene.robot.present) w.build_robot(w.scene.robot);
  if (w.scene.pusher.present && !w.scene.pusher.use_robot) w.build_pusher(w.scene.pusher);
  for (const Cloth& c : w.scene.cloths) w.build_cloth(c);
  w.hidden.assign(w.parts.size(), false);
  w.user_hidden.assign(w.parts.size(), false);
  w.hidden_now.assign(w.parts.size(), false);
  if (w.pusher_part >= 0) w.hidden[w.pusher_part] = true;
  w.part_poses.resize(w.parts.size());
  w.rebuild_world();
  // The cloths' render meshes: the soft bodies' faces over their nodes.
  for (std::size_t ci = 0; ci < w.cloths.size(); ++ci) {
    Impl::ClothObj& c = w.cloths[ci];
    RenderItem& item = w.pending_cloth_items[ci];
    const btSoftBody& b = *c.body;
    for (int f = 0; f < b.m_faces.size(); ++f) {
      std::array<int, 3> tri;
      for (int k = 0; k < 3; ++k) tri[k] = static_cast<int>(b.m_faces[f].m_n[k] - &b.m_nodes[0]);
      item.mesh.triangles.push_back(tri);
    }
    c.item = static_cast<int>(w.items.size());
    w.items.push_back(std::move(item));
  }
  w.pending_cloth_items.clear();
  return World(std::move(impl));
}

World World::from_scene_file(const std::string& path, std::uint64_t seed, const SceneOptions& options) {
  return from_scene(load_scene_file(path, options), seed);
}

const Scene& World::scene() const { return impl_->scene; }
double World::time() const { return impl_->time; }
double World::timestep() const { return impl_->scene.physics.timestep; }

void World::step(int steps) {
  if (steps < 0) invalid("expected steps >= 0, got " + std::to_string(steps));
  for (int i = 0; i < steps; ++i) impl_->step_once();
}

std::vector<std::string> World::body_names() const {
  std::vector<std::string> out;
  for (const auto& b : impl_->scene.bodies) out.push_back(b.name);
  return out;
}

Pose World::body_pose(const std::string& body) const { return impl_->part_pose(impl_->rigid_part[impl_->body_index(body)]); }

Eigen::Matrix<double, 6, 1> World::body_velocity(const std::string& body) const {
  const int i = impl_->body_index(body);
  const btRigidBody& rb = *impl_->rigid[i];
  const Eigen::Vector3d w = from_bt(rb.getAngularVelocity());
  const Eigen::Vector3d origin = body_pose(body).block<3, 1>(0, 3);
  const Eigen::Vector3d v = from_bt(rb.getLinearVelocity()) + w.cross(origin - from_bt(rb.getWorldTransform().getOrigin()));
  Eigen::Matrix<double, 6, 1> out;
  out << v, w;
  return out;
}

void World::set_body_pose(const std::string& body, const Pose& pose) {
  check_pose(pose, "pose");
  const int i = impl_->body_index(body);
  btRigidBody& rb = *impl_->rigid[i];
  const Pose T = pose * inverse(impl_->parts[impl_->rigid_part[i]].T_bullet_authored);
  rb.setWorldTransform(to_bt(T));
  rb.setInterpolationWorldTransform(to_bt(T));
  rb.updateInertiaTensor();
  rb.setLinearVelocity(btVector3(0, 0, 0));
  rb.setAngularVelocity(btVector3(0, 0, 0));
  rb.setInterpolationLinearVelocity(btVector3(0, 0, 0));
  rb.setInterpolationAngularVelocity(btVector3(0, 0, 0));
  rb.clearForces();
  impl_->world->updateSingleAabb(&rb);
}

void World::apply_force(const std::string& object, const std::string& link, const Eigen::Vector3d& force, const Eigen::Vector3d& point) {
  if (!force.allFinite() || !point.allFinite()) invalid("apply_force: force and point must be finite");
  int part = -1;
  for (std::size_t i = 0; i < impl_->scene.bodies.size(); ++i)
    if (impl_->scene.bodies[i].name == object) part = impl_->rigid_part[i];
  if (part < 0) {
    const auto& a = impl_->arts[impl_->art_index(object)];
    part = a.part[Impl::link_index(a, link) + 1];
  }
  impl_->pending.push_back({part, force, point});
}

std::vector<std::string> World::articulation_names() const {
  std::vector<std::string> out;
  for (const auto& a : impl_->arts) out.push_back(a.name);
  return out;
}

std::vector<std::string> World::joint_names(const std::string& articulation) const {
  return impl_->arts[impl_->art_index(articulation)].link_names;
}

Eigen::VectorXd World::joint_positions(const std::string& articulation) const {
  const auto& a = impl_->arts[impl_->art_index(articulation)];
  Eigen::VectorXd q(a.mb->getNumLinks());
  for (int i = 0; i < q.size(); ++i) q[i] = a.mb->getJointPos(i);
  return q;
}

Eigen::VectorXd World::joint_velocities(const std::string& articulation) const {
  const auto& a = impl_->arts[impl_->art_index(articulation)];
  Eigen::VectorXd q(a.mb->getNumLinks());
  for (int i = 0; i < q.size(); ++i) q[i] = a.mb->getJointVel(i);
  return q;
}

Pose World::link_pose(const std::string& articulation, const std::string& link) const {
  const auto& a = impl_->arts[impl_->art_index(articulation)];
  return impl_->part_pose(a.part[Impl::link_index(a, link) + 1]);
}

void World::set_joint_positions(const std::string& articulation, const Eigen::Ref<const Eigen::VectorXd>& q) {
  auto& a = impl_->arts[impl_->art_index(articulation)];
  if (q.size() != a.mb->getNumLinks())
    invalid("expected q with " + std::to_string(a.mb->getNumLinks()) + " values, got " + std::to_string(q.size()));
  for (int i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) invalid("q must be finite, but entry " + std::to_string(i) + " is " + std::to_string(q[i]));
    const Joint& j = a.joints[i].spec;
    if (q[i] < j.lower || q[i] > j.upper)
      invalid("q[" + std::to_string(i) + "] = " + std::to_string(q[i]) + " is outside [" + std::to_string(j.lower) + ", " +
              std::to_string(j.upper) + "]");
  }
  for (int i = 0; i < q.size(); ++i) {
    a.mb->setJointPos(i, q[i]);
    a.mb->setJointVel(i, 0.0);
  }
  impl_->update_kinematics(*a.mb);
}

bool World::has_robot() const { return impl_->robot != nullptr; }
Pose World::robot_base_pose() const { return impl_->need_robot().body.T_world_base; }

Eigen::VectorXd World::robot_q() const {
  const auto& r = impl_->need_robot();
  Eigen::VectorXd q(r.q_target.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = r.body.mb->getJointPos(r.arm[i]);
  return q;
}

Eigen::VectorXd World::robot_qd() const {
  const auto& r = impl_->need_robot();
  Eigen::VectorXd q(r.q_target.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = r.body.mb->getJointVel(r.arm[i]);
  return q;
}

double World::gripper_width() const {
  const auto& r = impl_->need_robot();
  return r.body.mb->getJointPos(r.fingers[0]) + r.body.mb->getJointPos(r.fingers[1]);
}

Pose World::robot_link_pose(const std::string& link) const {
  const auto& r = impl_->need_robot();
  auto it = r.links.find(link);
  if (it == r.links.end()) {
    std::string list;
    for (const auto& kv : r.links) list += (list.empty() ? "" : ", ") + kv.first;
    invalid("the robot has no link \"" + link + "\"; it has: " + list);
  }
  return impl_->part_pose(r.body.part[it->second.first + 1]) * it->second.second;
}

void World::set_robot_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  d2f::check_finite_vector(q, r.q_target.size(), "q");
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    r.body.mb->setJointPos(r.arm[i], q[i]);
    r.body.mb->setJointVel(r.arm[i], 0.0);
  }
  r.q_target = q;
  r.qd_target.setZero();
  r.torque_mode = false;
  impl_->update_kinematics(*r.body.mb);
}

void World::set_robot_targets(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  d2f::check_finite_vector(q, r.q_target.size(), "q");
  d2f::check_finite_vector(qd, r.q_target.size(), "qd");
  r.q_target = q.cwiseMax(r.arm_lower).cwiseMin(r.arm_upper);
  r.qd_target = qd;
  r.torque_mode = false;
}

void World::set_robot_torques(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  d2f::check_finite_vector(tau, r.q_target.size(), "tau");
  r.tau = tau;
  r.torque_mode = true;
}

bool World::robot_torque_control() const { return impl_->need_robot().torque_mode; }

TrajectoryResult World::follow_trajectory(const Eigen::Ref<const Eigen::VectorXd>& times, const Eigen::Ref<const Eigen::MatrixXd>& q,
                                          const TrajectoryOptions& options) {
  impl_->need_robot();
  const Eigen::Index K = times.size();
  if (K < 1) invalid("expected at least one waypoint, got times with 0 values");
  if (q.rows() != K || q.cols() != 7)
    invalid("expected q of shape (" + std::to_string(K) + ", 7), got (" + std::to_string(q.rows()) + ", " + std::to_string(q.cols()) + ")");
  d2f::check_finite(times, "times");
  d2f::check_finite(q, "q");
  for (Eigen::Index k = 1; k < K; ++k)
    if (!(times[k] > times[k - 1]))
      invalid("expected strictly increasing times, but times[" + std::to_string(k) + "] = " + std::to_string(times[k]) + " <= times[" +
              std::to_string(k - 1) + "]");
  return follow_trajectory(spline::JointTrajectory(times, q), options);
}

TrajectoryResult World::follow_trajectory(const spline::JointTrajectory& trajectory, const TrajectoryOptions& options) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  if (trajectory.waypoints() < 1) invalid("expected a non-empty trajectory");
  if (trajectory.dof() != 7) invalid("expected a trajectory of the 7 arm joints, got " + std::to_string(trajectory.dof()));
  if (r.arm.size() != 7) invalid("follow_trajectory: expected a 7-joint arm, the robot has " + std::to_string(r.arm.size()));
  if (trajectory.times()[0] < 0) invalid("expected the trajectory to start at t >= 0, got " + std::to_string(trajectory.times()[0]));
  if (!(options.kp > 0 && options.kp <= 1 && options.kd >= 0 && options.settle_time >= 0 && options.settle_time < 60))
    invalid("expected 0 < kp <= 1, kd >= 0, 0 <= settle_time < 60 s");
  const WorldState start = save_state();
  const double dt = timestep();
  const double t_end = trajectory.times()[trajectory.waypoints() - 1] + options.settle_time;
  const int n = static_cast<int>(std::ceil(t_end / dt - 1e-9));
  r.kp = options.kp;
  r.kd = options.kd;
  TrajectoryResult result;
  Eigen::Matrix<double, 7, 1> qref, vref;
  for (int s = 0; s < n; ++s) {
    trajectory.sample((s + 1) * dt, qref.data(), vref.data(), nullptr);
    r.q_target = qref;
    r.qd_target = vref;
    r.torque_mode = false;
    impl_->step_once();
    ++result.steps;
    if (!impl_->state_finite()) {
      restore_state(start);
      result.status = ActionStatus::kUnstable;
      return result;
    }
    for (int i = 0; i < 7; ++i)
      result.max_tracking_error = std::max(result.max_tracking_error, std::abs(qref[i] - r.body.mb->getJointPos(r.arm[i])));
  }
  r.qd_target.setZero();
  trajectory.sample(t_end, qref.data(), nullptr, nullptr);
  result.final_tracking_error = (qref - robot_q()).cwiseAbs().maxCoeff();
  return result;
}

// Steps for `duration` with the finger command just set, and reports the opening reached.
GripperResult World::settle_gripper(double duration) {
  GripperResult g;
  const int n = static_cast<int>(std::ceil(duration / timestep()));
  for (int s = 0; s < n; ++s) {
    impl_->step_once();
    ++g.steps;
  }
  g.width = gripper_width();
  return g;
}

GripperResult World::gripper_open(double width, double duration) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  if (!(width >= 0 && width <= 0.08)) invalid("expected a gripper width in [0, 0.08] m, got " + std::to_string(width));
  if (!(duration >= 0 && duration < 60)) invalid("expected a duration in [0, 60) s, got " + std::to_string(duration));
  r.finger_force_mode = false;
  r.finger_target = width / 2;
  // Opening lets go of any pinched cloth.
  for (auto& c : impl_->cloths) {
    for (int n = 0; n < c.nodes; ++n)
      if (c.anchored[n]) c.body->removeAnchor(n);
    std::fill(c.anchored.begin(), c.anchored.end(), 0);
  }
  return settle_gripper(duration);
}

GripperResult World::gripper_close(double force, double duration) {
  auto& r = const_cast<Impl::Robot&>(impl_->need_robot());
  if (!(force > 0 && force <= 140)) invalid("expected a grasp force in (0, 140] N (Franka's maximum), got " + std::to_string(force));
  if (!(duration >= 0 && duration < 60)) invalid("expected a duration in [0, 60) s, got " + std::to_string(duration));
  r.finger_force_mode = true;
  r.finger_force = force;
  GripperResult g = settle_gripper(duration);
  pinch_cloths();
  return g;
}

// The pinch (a cloth between closed fingers): the nodes inside the box the finger pads close over —
// along the hand's closing axis (y) within the opening plus the cloth's thickness (at least the pads'
// 12 mm half-width: the squeezed cloth gathers between them), along x within the pads' half-width
// (12 mm), along the approach (z) from 25 mm above the TCP to the fingertips (7.4 mm past it) plus the
// thickness — follow the left finger through deformable anchors from then on, until the gripper opens.
int World::pinch_cloths() {
  Impl& w = *impl_;
  if (w.cloths.empty() || !w.robot || !w.robot->links.count("panda_grasptarget")) return 0;
  const Pose T = robot_link_pose("panda_grasptarget");
  const Pose Ti = inverse(T);
  const double half_gap = gripper_width() / 2;
  int held = 0;
  btMultiBodyLinkCollider* finger = w.robot->body.colliders[w.robot->fingers[0] + 1].get();
  if (!finger) return 0;
  for (auto& c : w.cloths) {
    const double t = c.spec.thickness;
    for (int n = 0; n < c.nodes; ++n) {
      if (c.anchored[n] || c.pinned[n]) {
        held += c.anchored[n];
        continue;
      }
      const btVector3& x = c.body->m_nodes[n].m_x;
      const Eigen::Vector3d p = Ti.block<3, 3>(0, 0) * Eigen::Vector3d(x.x(), x.y(), x.z()) + Ti.block<3, 1>(0, 3);
      if (std::abs(p.y()) <= std::max(0.012, half_gap + t) && std::abs(p.x()) <= 0.012 && p.z() >= -0.025 && p.z() <= 0.0074 + t) {
        c.body->appendDeformableAnchor(n, finger);
        c.anchored[n] = 1;
        ++held;
      }
    }
  }
  return held;
}

PushResult World::push(double c_x, double c_y, double dir_x, double dir_y, double distance,
                       const std::function<void()>& on_step, int every) {
  Impl& w = *impl_;
  if (on_step && every < 1) invalid("push: expected every >= 1 step between on_step calls, got " + std::to_string(every));
  if (!w.pusher && !w.scene.pusher.use_robot) invalid("the scene \"" + w.scene.name + "\" has no pusher (add a 'pusher:' section)");
  if (!std::isfinite(c_x) || !std::isfinite(c_y) || !std::isfinite(dir_x) || !std::isfinite(dir_y) || !std::isfinite(distance))
    invalid("push: c_x, c_y, direction and distance must be finite");
  const double norm = std::hypot(dir_x, dir_y);
  if (norm < 1e-9) invalid("push: expected a non-zero direction, got (" + std::to_string(dir_x) + ", " + std::to_string(dir_y) + ")");
  if (!(distance >= 0 && distance <= 2.0)) invalid("push: expected a distance in [0, 2] m, got " + std::to_string(distance));
  const PusherSpec& ps = w.scene.pusher;
  const Eigen::Vector3d d(dir_x / norm, dir_y / norm, 0.0);
  if (ps.use_robot) {
    if (on_step) invalid("push: on_step is not supported with the robot as the pusher");
    return push_with_robot(c_x, c_y, d, distance);
  }
  const double z_push = ps.height + ps.length / 2, z_hover = z_push + 0.1;
  auto at = [](const Eigen::Vector3d& p) {
    Pose T = Pose::Identity();
    T.block<3, 1>(0, 3) = p;
    return T;
  };
  const Eigen::Vector3d start(c_x, c_y, z_push);
  // Blocked if the pusher would come down into something.
  PushResult result;
  struct Overlap : btCollisionWorld::ContactResultCallback {
    bool hit = false;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int, const btCollisionObjectWrapper*, int, int) override {
      if (cp.getDistance() < -1e-4) hit = true;
      return 0;
    }
  };
  // The world before the push, the pusher parked: what a failed push (unstable, or a throwing hook) returns to.
  const WorldState before = save_state();
  for (const double z : {z_push, z_hover}) {
    w.place_pusher(at(Eigen::Vector3d(c_x, c_y, z)));
    Overlap cb;
    w.world->contactTest(w.pusher.get(), cb);
    if (cb.hit) {
      w.place_pusher(w.park_pose());
      result.status = ActionStatus::kBlocked;
      return result;
    }
  }
  w.hidden[w.pusher_part] = false;
  w.pusher_parked = false;
  w.place_pusher(at(start + Eigen::Vector3d(0, 0, 0.1)));
  const double v = ps.speed * timestep();
  // A throwing hook leaves the world as it was before the push (nothing half-done).
  auto call_hook = [&]() {
    try {
      on_step();
    } catch (...) {
      restore_state(before);
      throw;
    }
  };
  // Piecewise-linear path: down, along the push, up.
  const std::vector<Eigen::Vector3d> path{start + Eigen::Vector3d(0, 0, 0.1), start, start + distance * d,
                                          start + distance * d + Eigen::Vector3d(0, 0, 0.1)};
  Eigen::Vector3d p = path[0];
  for (std::size_t leg = 1; leg < path.size(); ++leg) {
    const Eigen::Vector3d delta = path[leg] - path[leg - 1];
    const int n = std::max(1, static_cast<int>(std::ceil(delta.norm() / v)));
    for (int s = 1; s <= n; ++s) {
      p = path[leg - 1] + delta * (static_cast<double>(s) / n);
      w.move_pusher(at(p));
      w.step_once();
      ++result.steps;
      if (!w.state_finite()) {
        restore_state(before);
        result.status = ActionStatus::kUnstable;
        return result;
      }
      if (on_step && result.steps % every == 0) call_hook();
    }
    if (leg == 2) result.distance = (p - start).dot(d);
  }
  w.place_pusher(w.park_pose());
  w.hidden[w.pusher_part] = true;
  w.pusher_parked = true;
  if (on_step) call_hook();
  return result;
}

// The Franka as the pusher: fingers closed, hand pointing down with its x axis along the push, the
// fingertips (7.4 mm past the TCP in franka_panda.urdf) at the pusher height; a straight TCP line
// solved by IK every centimetre, executed by the joint motors like any trajectory.
PushResult World::push_with_robot(double c_x, double c_y, const Eigen::Vector3d& d, double distance) {
  Impl& w = *impl_;
  auto& r = const_cast<Impl::Robot&>(w.need_robot());
  if (!r.kinematics) invalid("push: the robot has no panda_grasptarget link to push with");
  const PusherSpec& ps = w.scene.pusher;
  constexpr double kTipBelowTcp = 0.1124 - 0.105;
  Eigen::Matrix3d R;
  const Eigen::Vector3d z(0, 0, -1);
  R << d, z.cross(d), z;
  const Pose T_robot_world = inverse(r.body.T_world_base);
  const Eigen::Vector3d start(c_x, c_y, ps.height + kTipBelowTcp), lift(0, 0, 0.1);
  PushResult result;
  // Joint waypoints along a straight TCP line a → b, every centimetre; false if IK fails.
  auto line = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, Eigen::VectorXd& seed, std::vector<Eigen::VectorXd>& out) {
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
    for (int i = 1; i <= n; ++i) {
      Pose T = Pose::Identity();
      T.block<3, 3>(0, 0) = R;
      T.block<3, 1>(0, 3) = a + (b - a) * (static_cast<double>(i) / n);
      const auto sol = r.kinematics->ik(T_robot_world * T, seed);
      if (!sol.success()) return false;
      seed = sol.q;
      out.push_back(sol.q);
    }
    return true;
  };
  std::vector<Eigen::VectorXd> approach, stroke, away;
  Eigen::VectorXd seed = robot_q();
  Pose hover = Pose::Identity();
  hover.block<3, 3>(0, 0) = R;
  hover.block<3, 1>(0, 3) = start + lift;
  const auto first = r.kinematics->ik(T_robot_world * hover, seed);
  if (!first.success()) {
    result.status = ActionStatus::kUnreachable;
    return result;
  }
  seed = first.q;
  approach.push_back(first.q);
  const Eigen::Vector3d end = start + distance * d;
  if (!line(start + lift, start, seed, approach) || !line(start, end, seed, stroke) || !line(end, end + lift, seed, away)) {
    result.status = ActionStatus::kUnreachable;
    return result;
  }
  // Timed legs: the move to the hover pose at ≤ 0.8 rad/s (≥ 1 s), then the lines at the push speed.
  auto run = [&](const Eigen::VectorXd& from, const std::vector<Eigen::VectorXd>& q, double first_dt, double dt) {
    Eigen::VectorXd times(static_cast<Eigen::Index>(q.size()) + 1);
    Eigen::MatrixXd Q(times.size(), 7);
    times[0] = 0.0;
    Q.row(0) = from.transpose();
    for (std::size_t i = 0; i < q.size(); ++i) {
      times[static_cast<Eigen::Index>(i) + 1] = first_dt + dt * static_cast<double>(i);
      Q.row(static_cast<Eigen::Index>(i) + 1) = q[i].transpose();
    }
    TrajectoryOptions o;
    o.settle_time = 0.05;
    const TrajectoryResult t = follow_trajectory(times, Q, o);
    result.steps += t.steps;
    return t.status;
  };
  r.finger_force_mode = true;  // close the fingers while approaching
  r.finger_force = 20.0;
  const double step_dt = 0.01 / ps.speed;
  const double to_hover = std::max(1.0, (approach[0] - robot_q()).cwiseAbs().maxCoeff() / 0.8);
  const std::vector<Eigen::VectorXd> down(approach.begin() + 1, approach.end());
  ActionStatus s = run(robot_q(), {approach[0]}, to_hover, step_dt);
  if (s == ActionStatus::kCompleted) s = run(robot_q(), down, step_dt, step_dt);
  const Eigen::Vector3d tcp0 = robot_link_pose("panda_grasptarget").block<3, 1>(0, 3);
  if (s == ActionStatus::kCompleted) s = run(robot_q(), stroke, step_dt, step_dt);
  result.distance = (robot_link_pose("panda_grasptarget").block<3, 1>(0, 3) - tcp0).dot(d);
  if (s == ActionStatus::kCompleted) s = run(robot_q(), away, step_dt, step_dt);
  result.status = s;
  return result;
}

// ---- cloths

std::vector<std::string> World::cloth_names() const {
  std::vector<std::string> out;
  for (const auto& c : impl_->cloths) out.push_back(c.spec.name);
  return out;
}

int World::Impl::cloth_index(const std::string& name) const {
  for (std::size_t i = 0; i < cloths.size(); ++i)
    if (cloths[i].spec.name == name) return static_cast<int>(i);
  std::string list;
  for (const auto& c : cloths) list += (list.empty() ? "" : ", ") + c.spec.name;
  invalid("unknown cloth \"" + name + "\"; the scene has: " + (list.empty() ? "none" : list));
}

Pose World::cloth_pose(const std::string& cloth) const { return impl_->cloths[impl_->cloth_index(cloth)].spec.pose; }

Eigen::MatrixXd World::cloth_nodes(const std::string& cloth) const {
  const auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  Eigen::MatrixXd X(c.nodes, 3);
  for (int n = 0; n < c.nodes; ++n)
    for (int k = 0; k < 3; ++k) X(n, k) = c.body->m_nodes[n].m_x[k];
  return X;
}

Eigen::MatrixXd World::cloth_velocities(const std::string& cloth) const {
  const auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  Eigen::MatrixXd V(c.nodes, 3);
  for (int n = 0; n < c.nodes; ++n)
    for (int k = 0; k < 3; ++k) V(n, k) = c.body->m_nodes[n].m_v[k];
  return V;
}

Eigen::MatrixXi World::cloth_faces(const std::string& cloth) const {
  const auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  const auto& tris = impl_->items[c.item].mesh.triangles;
  Eigen::MatrixXi F(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) F(static_cast<Eigen::Index>(f), k) = tris[f][k];
  return F;
}

int World::cloth_anchored(const std::string& cloth) const {
  const auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  return static_cast<int>(std::count(c.anchored.begin(), c.anchored.end(), 1));
}

void World::set_cloth_nodes(const std::string& cloth, const Eigen::Ref<const Eigen::MatrixXd>& positions) {
  auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  if (positions.rows() != c.nodes || positions.cols() != 3)
    invalid("expected cloth positions of shape (" + std::to_string(c.nodes) + ", 3), got (" + std::to_string(positions.rows()) + ", " +
            std::to_string(positions.cols()) + ")");
  d2f::check_finite(positions, "positions");
  if (positions.cwiseAbs().maxCoeff() > kMaxScenePosition) invalid("cloth positions must lie within 1000 m of the origin");
  for (int n = 0; n < c.nodes; ++n) {
    btSoftBody::Node& node = c.body->m_nodes[n];
    node.m_x = btVector3(positions(n, 0), positions(n, 1), positions(n, 2));
    node.m_q = node.m_x;
    node.m_v = node.m_vn = btVector3(0, 0, 0);
  }
  c.body->updateNormals();
  c.body->updateBounds();
  c.body->updateNodeTree(false, false);
  c.body->updateFaceTree(false, false);
}

ClothDragResult World::drag_cloth(const std::string& cloth, const std::vector<int>& nodes, const Eigen::Vector3d& displacement,
                                  double duration) {
  Impl& w = *impl_;
  auto& c = w.cloths[w.cloth_index(cloth)];
  if (nodes.empty()) invalid("drag_cloth: expected at least one node");
  for (int n : nodes)
    if (n < 0 || n >= c.nodes) invalid("drag_cloth: node " + std::to_string(n) + " is not in [0, " + std::to_string(c.nodes) + ")");
  if (!displacement.allFinite() || displacement.norm() > 10.0) invalid("drag_cloth: the displacement must be finite, at most 10 m");
  if (!(duration >= 0 && duration < 60)) invalid("drag_cloth: expected a duration in [0, 60) s, got " + std::to_string(duration));
  const double dt = timestep();
  const int steps = std::max(1, static_cast<int>(std::ceil(duration / dt - 1e-9)));
  const WorldState before = save_state();
  // The nodes not yet held are anchored to the kinematic handle where they are now.
  for (int n : nodes) {
    if (c.pinned[n]) continue;
    if (c.anchored[n]) {
      c.body->removeAnchor(n);
      c.anchored[n] = 0;
    }
    c.pinned[n] = 1;
    c.body->appendDeformableAnchor(n, c.handle.get());
  }
  ClothDragResult r;
  const Eigen::Vector3d start = c.handle_at;
  for (int s = 1; s <= steps; ++s) {
    c.handle_at = start + displacement * (static_cast<double>(s) / steps);
    btTransform T = c.handle->getWorldTransform();
    c.handle->setInterpolationWorldTransform(T);
    T.setOrigin(to_bt(c.handle_at));
    c.handle->setWorldTransform(T);  // Bullet derives the kinematic velocity from the motion
    w.step_once();
    ++r.steps;
    if (!w.state_finite()) {
      restore_state(before);
      r.status = ActionStatus::kUnstable;
      return r;
    }
  }
  return r;
}

void World::release_cloth(const std::string& cloth) {
  auto& c = impl_->cloths[impl_->cloth_index(cloth)];
  for (int n = 0; n < c.nodes; ++n)
    if (c.pinned[n]) {
      c.pinned[n] = 0;
      c.body->removeAnchor(n);
    }
}

const std::vector<Camera>& World::cameras() const { return impl_->scene.cameras; }

int World::camera_index(const std::string& name) const {
  const auto& c = impl_->scene.cameras;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i].name == name) return static_cast<int>(i);
  std::string list;
  for (const auto& x : c) list += (list.empty() ? "" : ", ") + x.name;
  invalid("unknown camera \"" + name + "\"; the scene has: " + (list.empty() ? "none" : list));
}

RgbdImage World::render(const Camera& camera) const {
  RgbdImage out;
  render(camera, out);
  return out;
}

void World::render(const Camera& camera, RgbdImage& out) const {
  if (camera.width < 1 || camera.height < 1 || camera.width > 8192 || camera.height > 8192)
    invalid("camera size must be in [1, 8192], got " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  // K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]]: anything else is singular or not a pinhole; the
  // rasteriser works in float, so every entry stays far inside float's range.
  const Eigen::Matrix3d& K = camera.K;
  if (!K.allFinite() || !(K(0, 0) >= 1e-3 && K(0, 0) <= 1e7) || !(K(1, 1) >= 1e-3 && K(1, 1) <= 1e7) ||
      std::abs(K(0, 1)) > 1e7 || std::abs(K(0, 2)) > 1e7 || std::abs(K(1, 2)) > 1e7 || K(1, 0) != 0.0 || K(2, 0) != 0.0 ||
      K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    std::ostringstream os;
    os << "camera K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy in [1e-3, 1e7] and |s|, |cx|, |cy| <= 1e7, got "
       << K.format(Eigen::IOFormat(Eigen::StreamPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]"));
    invalid(os.str());
  }
  check_pose(camera.T_robot_cam, "T_robot_cam");
  if (!(camera.near > 0 && camera.far > camera.near && camera.far <= 1e4)) invalid("camera needs 0 < near < far <= 1e4 m");
  Impl& w = *impl_;
  for (std::size_t i = 0; i < w.parts.size(); ++i) w.part_poses[i] = w.part_pose(static_cast<int>(i));
  for (const auto& c : w.cloths) {
    auto& vertices = w.items[c.item].mesh.vertices;
    for (int n = 0; n < c.nodes; ++n) {
      const btVector3& x = c.body->m_nodes[n].m_x;
      vertices[n] = Eigen::Vector3f(static_cast<float>(x.x()), static_cast<float>(x.y()), static_cast<float>(x.z()));
    }
  }
  // Cameras are placed in the robot frame; the renderer works in the world frame.
  Camera cw = camera;
  if (w.robot) cw.T_robot_cam = w.robot->body.T_world_base * camera.T_robot_cam;
  for (std::size_t i = 0; i < w.parts.size(); ++i) w.hidden_now[i] = w.hidden[i] || w.user_hidden[i];
  w.raster.render(w.items, w.part_poses, w.hidden_now, cw, out);
}

void World::set_visible(const std::string& object, bool visible) {
  Impl& w = *impl_;
  int matched = 0;
  for (const auto& item : w.items) {
    const std::string& label = w.labels[item.seg_id];
    if (label == object || (label.size() > object.size() && label.compare(0, object.size(), object) == 0 && label[object.size()] == '/')) {
      w.user_hidden[item.part] = !visible;
      ++matched;
    }
  }
  if (matched == 0) {
    std::string list;
    for (std::size_t i = 1; i < w.labels.size(); ++i) list += (list.empty() ? "" : ", ") + w.labels[i];
    invalid("set_visible: no object \"" + object + "\"; labels are: " + list);
  }
}

const std::vector<std::string>& World::segmentation_labels() const { return impl_->labels; }

int World::segmentation_id(const std::string& object, const std::string& link) const {
  const std::string label = link.empty() ? object : object + "/" + link;
  auto it = impl_->seg_ids.find(label);
  if (it == impl_->seg_ids.end()) {
    // An articulation's base by its bare name.
    auto base = impl_->seg_ids.find(object + "/base");
    if (link.empty() && base != impl_->seg_ids.end()) return base->second;
    invalid("no segmentation label \"" + label + "\"");
  }
  return it->second;
}

// State layout: step count; per rigid body origin(3) basis(9) v(3) w(3); per multibody base origin, basis, v, w and
// q, qd per link; robot targets; pusher pose and parked flag.
WorldState World::save_state() const {
  const Impl& w = *impl_;
  WorldState s;
  s.time = w.time;
  s.layout = w.layout();
  auto& v = s.values;
  v.push_back(static_cast<double>(w.steps));
  // Transforms as origin + full basis: a quaternion round trip would not be bit-exact.
  auto put_tf = [&](const btTransform& t) {
    const btVector3 p = t.getOrigin();
    const btMatrix3x3& R = t.getBasis();
    v.insert(v.end(), {p.x(), p.y(), p.z()});
    for (int r = 0; r < 3; ++r) v.insert(v.end(), {R[r][0], R[r][1], R[r][2]});
  };
  auto put_v = [&](const btVector3& x) { v.insert(v.end(), {x.x(), x.y(), x.z()}); };
  for (const auto& b : w.rigid) {
    put_tf(b->getWorldTransform());
    put_v(b->getLinearVelocity());
    put_v(b->getAngularVelocity());
  }
  auto put_mb = [&](const btMultiBody& mb) {
    put_tf(mb.getBaseWorldTransform());
    put_v(mb.getBaseVel());
    put_v(mb.getBaseOmega());
    for (int i = 0; i < mb.getNumLinks(); ++i) v.insert(v.end(), {mb.getJointPos(i), mb.getJointVel(i)});
  };
  for (const auto& a : w.arts) put_mb(*a.mb);
  if (w.robot) {
    const auto& r = *w.robot;
    put_mb(*r.body.mb);
    for (Eigen::Index i = 0; i < r.q_target.size(); ++i) v.insert(v.end(), {r.q_target[i], r.qd_target[i]});
    v.insert(v.end(), {r.kp, r.kd, r.finger_force_mode ? 1.0 : 0.0, r.finger_target, r.finger_force});
  }
  if (w.pusher) {
    put_tf(w.pusher->getWorldTransform());
    v.push_back(w.pusher_parked ? 1.0 : 0.0);
  }
  // per cloth node: x, v, anchored, anchor point in the finger frame, pinned
  for (const auto& c : w.cloths) {
    std::vector<const btSoftBody::DeformableNodeRigidAnchor*> anchor(c.nodes, nullptr);
    for (int a = 0; a < c.body->m_deformableAnchors.size(); ++a)
      anchor[c.body->m_deformableAnchors[a].m_node - &c.body->m_nodes[0]] = &c.body->m_deformableAnchors[a];
    for (int n = 0; n < c.nodes; ++n) {
      put_v(c.body->m_nodes[n].m_x);
      put_v(c.body->m_nodes[n].m_v);
      v.push_back(c.anchored[n] ? 1.0 : 0.0);
      put_v(anchor[n] ? anchor[n]->m_local : btVector3(0, 0, 0));
      v.push_back(c.pinned[n] ? 1.0 : 0.0);
    }
    v.insert(v.end(), {c.handle_at.x(), c.handle_at.y(), c.handle_at.z()});
  }
  return s;
}

// A state's values must be ones the world can hold, whatever their source (a state built by hand with
// layout 0 is not fingerprinted): a step count that is an integer, rotations that are rotations,
// positions, velocities and gains within physical bounds, flags that are 0 or 1.
void World::Impl::check_state_values(const std::vector<double>& v) const {
  constexpr double kMaxPosition = 1e4, kMaxSpeed = 1e4, kMaxGain = 1e9;
  std::size_t k = 0;
  auto bad = [&](std::size_t i, const std::string& what) {
    std::ostringstream os;
    os << "restore_state: value " << i << " (" << what << ") is " << v[i];
    invalid(os.str());
  };
  auto within = [&](double bound, const char* what) {
    if (std::abs(v[k]) > bound) bad(k, std::string(what) + ", |x| must be <= " + std::to_string(bound));
    ++k;
  };
  if (v[0] != std::floor(v[0]) || v[0] < 0.0 || v[0] > 2147483647.0) bad(0, "the step count, an integer in [0, 2^31)");
  k = 1;
  auto tf = [&]() {
    for (int c = 0; c < 3; ++c) within(kMaxPosition, "a position [m]");
    Eigen::Matrix3d r;
    for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = v[k + i];
    if ((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0.0) {
      bad(k, "the first entry of a rotation matrix that is not a rotation");
    }
    k += 9;
  };
  auto vel = [&]() {
    for (int c = 0; c < 3; ++c) within(kMaxSpeed, "a velocity");
  };
  auto flag = [&](const char* what) {
    if (v[k] != 0.0 && v[k] != 1.0) bad(k, std::string(what) + ", 0 or 1");
    ++k;
  };
  auto mb = [&](const btMultiBody& body) {
    tf();
    vel();
    vel();
    for (int i = 0; i < body.getNumLinks(); ++i) {
      within(kMaxPosition, "a joint position");
      within(kMaxSpeed, "a joint velocity");
    }
  };
  for (std::size_t b = 0; b < rigid.size(); ++b) {
    tf();
    vel();
    vel();
  }
  for (const auto& a : arts) mb(*a.mb);
  if (robot) {
    mb(*robot->body.mb);
    for (Eigen::Index i = 0; i < 2 * robot->q_target.size(); ++i) within(kMaxPosition, "a joint target");
    for (int i = 0; i < 2; ++i) {
      if (!(v[k] >= 0.0 && v[k] <= kMaxGain)) bad(k, "a gain, in [0, 1e9]");
      ++k;
    }
    flag("the finger force mode");
    within(1.0, "the finger target [m]");
    if (!(v[k] >= 0.0 && v[k] <= 1e4)) bad(k, "the finger force [N], in [0, 1e4]");
    ++k;
  }
  if (pusher) {
    tf();
    flag("the pusher's parked flag");
  }
  for (const auto& c : cloths) {
    for (int n = 0; n < c.nodes; ++n) {
      for (int i = 0; i < 3; ++i) within(kMaxPosition, "a cloth node position [m]");
      vel();
      flag("a cloth node's anchored flag");
      for (int i = 0; i < 3; ++i) within(kMaxPosition, "a cloth anchor point [m]");
      flag("a cloth node's pinned flag");
    }
    for (int j = 0; j < 3; ++j) within(kMaxPosition, "the cloth handle's position [m]");
  }
  D2F_DEMAND(k == v.size(), "restore_state: the state checks and the layout disagree");
}

void World::restore_state(const WorldState& s) {
  Impl& w = *impl_;
  if (s.layout != 0 && s.layout != w.layout())
    invalid("restore_state: the state was saved by a world of another structure (another scene: other bodies, "
            "articulations or robot); restore it into a world built from the same scene file");
  const WorldState probe = save_state();
  if (s.values.size() != probe.values.size())
    invalid("restore_state: the state has " + std::to_string(s.values.size()) + " values, this world's has " +
            std::to_string(probe.values.size()) + " (a state from another scene?)");
  for (std::size_t i = 0; i < s.values.size(); ++i)
    if (!std::isfinite(s.values[i])) invalid("restore_state: value " + std::to_string(i) + " is not finite");
  if (!std::isfinite(s.time) || s.time < 0.0) invalid("restore_state: time must be finite and >= 0");
  w.check_state_values(s.values);
  std::size_t k = 0;
  const std::vector<double>& v = s.values;
  auto get_tf = [&v, &k]() {
    const double* p = v.data() + k;
    k += 12;
    return btTransform(btMatrix3x3(p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11]), btVector3(p[0], p[1], p[2]));
  };
  auto get_v = [&v, &k]() {
    const double* p = v.data() + k;
    k += 3;
    return btVector3(p[0], p[1], p[2]);
  };
  w.steps = static_cast<int>(v[k++]);
  w.time = s.time;
  for (auto& b : w.rigid) {
    const btTransform t = get_tf();
    b->setWorldTransform(t);
    b->setInterpolationWorldTransform(t);
    b->updateInertiaTensor();  // the world-frame inverse inertia is cached
    const btVector3 lv = get_v(), av = get_v();
    b->setLinearVelocity(lv);
    b->setAngularVelocity(av);
    b->setInterpolationLinearVelocity(lv);
    b->setInterpolationAngularVelocity(av);
    b->clearForces();
  }
  auto get_mb = [&](btMultiBody& mb) {
    mb.setBaseWorldTransform(get_tf());
    mb.setBaseVel(get_v());
    mb.setBaseOmega(get_v());
    for (int i = 0; i < mb.getNumLinks(); ++i) {
      mb.setJointPos(i, v[k]);
      mb.setJointVel(i, v[k + 1]);
      k += 2;
    }
    mb.clearForcesAndTorques();
    w.update_kinematics(mb);
  };
  for (auto& a : w.arts) get_mb(*a.mb);
  if (w.robot) {
    auto& r = *w.robot;
    get_mb(*r.body.mb);
    for (Eigen::Index i = 0; i < r.q_target.size(); ++i) {
      r.q_target[i] = v[k];
      r.qd_target[i] = v[k + 1];
      k += 2;
    }
    r.kp = v[k];
    r.kd = v[k + 1];
    r.finger_force_mode = v[k + 2] != 0.0;
    r.finger_target = v[k + 3];
    r.finger_force = v[k + 4];
    k += 5;
  }
  if (w.pusher) {
    const btTransform t = get_tf();
    w.pusher->setWorldTransform(t);
    w.pusher->setInterpolationWorldTransform(t);
    w.pusher->setLinearVelocity(btVector3(0, 0, 0));
    w.pusher_parked = v[k++] != 0.0;
    w.hidden[w.pusher_part] = w.pusher_parked;
  }
  for (auto& c : w.cloths) {
    for (int n = 0; n < c.nodes; ++n) {
      btSoftBody::Node& node = c.body->m_nodes[n];
      node.m_x = get_v();
      node.m_v = get_v();
      c.anchored[n] = v[k++] != 0.0;
      const btVector3 local = get_v();
      for (int i = 0; i < 3; ++i) c.local[3 * n + i] = local[i];
      c.pinned[n] = v[k++] != 0.0;
    }
    c.handle_at = Eigen::Vector3d(v[k], v[k + 1], v[k + 2]);
    k += 3;
    c.body->m_deformableAnchors.clear();  // the rebuild re-anchors from `local`
  }
  w.pending.clear();
  w.rebuild_world();
}

TaskResult World::success() const {
  const Impl& w = *impl_;
  const TaskSpec& t = w.scene.task;
  TaskResult r;
  std::ostringstream msg;
  switch (t.type) {
    case TaskType::kNone:
      throw d2f::Error("the scene \"" + w.scene.name + "\" has no task");
    case TaskType::kCoverBowl: {
      // paper, Tasks "Cover Bowl": the share of the bowl's top disk under cloth, seen from above.
      const Pose B = body_pose(t.container);
      const auto& c = w.cloths[w.cloth_index(t.object)];
      r.value = covered_fraction(c, B.block<2, 1>(0, 3), t.container_radius, B(2, 3));
      r.success = r.value >= t.threshold;
      msg << "scarf covers " << r.value * 100 << " % of the bowl's top (needed " << t.threshold * 100 << " %)";
      break;
    }
    case TaskType::kPushT: {
      const Pose T = body_pose(t.object);
      r.value = (T.block<2, 1>(0, 3) - t.goal.block<2, 1>(0, 3)).norm();
      const Eigen::Matrix3d R = t.goal.block<3, 3>(0, 0).transpose() * T.block<3, 3>(0, 0);
      r.value2 = std::abs(std::atan2(R(1, 0), R(0, 0)));
      r.success = r.value <= t.position_tolerance && r.value2 <= t.angle_tolerance;
      msg << "T-block " << r.value * 100 << " cm and " << r.value2 * 180 / M_PI << " deg from the goal (tolerance "
          << t.position_tolerance * 100 << " cm, " << t.angle_tolerance * 180 / M_PI << " deg)";
      break;
    }
    case TaskType::kBreadInBowl: {
      const Pose B = body_pose(t.container);
      const Eigen::Vector3d p = inverse(B).block<3, 3>(0, 0) * (body_pose(t.object).block<3, 1>(0, 3) - B.block<3, 1>(0, 3));
      r.value = p.head<2>().norm();
      r.value2 = p.z();
      r.success = r.value < t.container_radius && p.z() > 0 && p.z() < t.container_height;
      msg << "bread " << r.value * 100 << " cm from the bowl axis (inside radius " << t.container_radius * 100 << " cm), "
          << p.z() * 100 << " cm above the bowl bottom (rim " << t.container_height * 100 << " cm)";
      break;
    }
    case TaskType::kOpenOven:
    case TaskType::kOpenDrawer:
    case TaskType::kOpenDoor:
    case TaskType::kOpenCabinet: {
      const auto& a = w.arts[w.art_index(t.object)];
      const int j = Impl::link_index(a, t.joint);
      const Joint& spec = a.joints[j].spec;
      const double q = a.mb->getJointPos(j);
      if (t.type == TaskType::kOpenDrawer) {
        r.value = (q - spec.lower) / (spec.upper - spec.lower);
        msg << "drawer at " << r.value * 100 << " % of its travel (needed " << t.threshold * 100 << " %)";
      } else {
        r.value = q - spec.lower;
        msg << (t.type == TaskType::kOpenOven ? "oven door" : t.type == TaskType::kOpenCabinet ? "cabinet door" : "door") << " open " << r.value * 180 / M_PI << " deg (needed "
            << t.threshold * 180 / M_PI << " deg)";
      }
      r.success = r.value >= t.threshold;
      break;
    }
  }
  r.message = msg.str();
  return r;
}

}  // namespace d2f::sim

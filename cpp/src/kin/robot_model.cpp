// RobotModel: URDF (urdfdom) → KDL tree (kdl_parser) → KDL chain; FK by KDL's recursive solver, the
// Jacobian in one pass over KDL's segments, limits from the URDF, and a joint-limit-respecting
// Levenberg–Marquardt IK.

#include <d2f/core/check.hpp>
#include <d2f/core/error.hpp>
#include <d2f/kin/robot_model.hpp>

#include "urdf_checks.hpp"

#include <console_bridge/console.h>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace d2f::kin {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw std::invalid_argument(message); }

// urdfdom reports parse errors through console_bridge, a process-wide logger. While we parse, a
// handler collects them so they can go into the exception message instead of onto stderr.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!text_.empty()) text_ += "; ";
      text_ += text;
    }
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

std::mutex& console_mutex() {
  static std::mutex mutex;
  return mutex;
}

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& xml, const std::string& origin) {
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) invalid("malformed URDF (" + origin + "): the text is empty");
  detail::check_urdf_text(xml, origin);
  CollectingHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(console_mutex());
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&handler);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.log(e.what(), console_bridge::CONSOLE_BRIDGE_LOG_ERROR, "", 0);
    }
    console_bridge::useOutputHandler(previous);
  }
  if (!model) {
    invalid("malformed URDF (" + origin + "): " + (handler.text().empty() ? "urdfdom could not parse it" : handler.text()));
  }
  // KDL cannot give the root link an inertia and kdl_parser warns about it on stderr for every load;
  // inertia plays no part in kinematics, so the root's is dropped from our private copy.
  detail::check_urdf_model(*model, origin);
  if (model->root_link_) model->root_link_->inertial.reset();
  return model;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "'" : ", '") + n + "'";
  return out;
}

}  // namespace

struct RobotModel::Impl {
  // The model; immutable once `build` has returned it.
  std::string name;
  std::string base;
  std::string tip;
  KDL::Chain chain;
  std::vector<std::string> joint_names;
  std::vector<std::string> link_names;    // base, then the child link of each segment
  std::vector<int> link_segment;          // per link: number of chain segments up to it
  std::unordered_map<std::string, int> link_lookup;
  Eigen::VectorXd lower, upper, velocity, effort;
  std::vector<char> prismatic;            // per moving joint
  Eigen::Vector3d reach_center = Eigen::Vector3d::Zero();  // origin of the first moving joint [m]
  double reach_radius = 0.0;                               // upper bound of ‖p_tip − reach_center‖ [m]

  // Each chain segment as FK needs it. KDL's Segment::pose(q) is not used at query time: KDL::Joint
  // caches its last rotation in `mutable` members (joint.hpp: joint_pose, q_previous), a data race
  // when threads share a chain. A joint moves its segment by a rotation of angle q about the line
  // (axis, origin) — or a translation q·axis — applied before the segment's pose at q = 0.
  struct Segment {
    enum Kind { kFixed, kRevolute, kPrismatic } kind = kFixed;
    KDL::Vector axis, origin;  // unit axis and a point on it, in the segment's parent frame
    KDL::Frame rest;           // the segment's pose at q = 0
  };
  std::vector<Segment> segments;

  explicit Impl(KDL::Chain c) : chain(std::move(c)) {
    for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
      const KDL::Segment& seg = chain.getSegment(s);
      const KDL::Joint& joint = seg.getJoint();
      const KDL::Joint::JointType t = joint.getType();
      Segment info;
      info.rest = seg.pose(0.0);
      if (t != KDL::Joint::Fixed) {
        const bool is_prismatic = t == KDL::Joint::TransAxis || t == KDL::Joint::TransX || t == KDL::Joint::TransY ||
                                  t == KDL::Joint::TransZ;
        prismatic.push_back(is_prismatic);
        info.kind = is_prismatic ? Segment::kPrismatic : Segment::kRevolute;
        info.axis = joint.JointAxis();
        info.axis.Normalize();
        info.origin = joint.JointOrigin();
      }
      segments.push_back(info);
    }
  }

  // The segment's pose in its parent's frame at joint value q.
  static KDL::Frame segment_pose(const Segment& s, double q) {
    switch (s.kind) {
      case Segment::kRevolute: {
        const KDL::Rotation r = KDL::Rotation::Rot2(s.axis, q);
        return KDL::Frame(r, s.origin - r * s.origin) * s.rest;
      }
      case Segment::kPrismatic: return KDL::Frame(s.axis * q) * s.rest;
      case Segment::kFixed: break;
    }
    return s.rest;
  }

  int dof() const { return static_cast<int>(chain.getNrOfJoints()); }

  static void to_pose(const KDL::Frame& f, Pose& pose) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pose(r, c) = f.M(r, c);
      pose(r, 3) = f.p(r);
    }
    pose.row(3) << 0.0, 0.0, 0.0, 1.0;
  }

  // Pose of the frame after the first `count` chain segments (−1: all) at q: the product of the
  // segments' poses, as KDL's ChainFkSolverPos_recursive forms it, without its state. Allocation-free.
  void fk_segments(const double* q, int n_segments, Pose& pose) const {
    const unsigned count = n_segments < 0 ? static_cast<unsigned>(segments.size()) : static_cast<unsigned>(n_segments);
    KDL::Frame t = KDL::Frame::Identity();
    for (unsigned s = 0, j = 0; s < count; ++s) {
      const Segment& seg = segments[s];
      t = t * segment_pose(seg, seg.kind == Segment::kFixed ? 0.0 : q[j++]);
    }
    to_pose(t, pose);
  }

  // One pass along the chain for the tip pose and the geometric Jacobian at q: each moving joint's
  // (unit) axis a_j and a point p_j on it in the base frame, then column j is [a_j × (p_tip − p_j); a_j]
  // (revolute) or [a_j; 0] (prismatic) — what KDL's ChainJntToJacSolver computes, without a second
  // FK pass. Per-joint state on the stack (dof ≤ kMaxDof); `out` must already have N columns.
  template <typename JacobianOut>
  void fk_jacobian(const double* q, Pose& pose, JacobianOut& out) const {
    KDL::Vector axis[kMaxDof], point[kMaxDof];
    KDL::Frame t = KDL::Frame::Identity();
    for (unsigned s = 0, j = 0; s < segments.size(); ++s) {
      const Segment& seg = segments[s];
      if (seg.kind == Segment::kFixed) {
        t = t * seg.rest;
        continue;
      }
      axis[j] = t.M * seg.axis;
      point[j] = t * seg.origin;
      t = t * segment_pose(seg, q[j]);
      ++j;
    }
    to_pose(t, pose);
    for (int j = 0; j < dof(); ++j) {
      const KDL::Vector& a = axis[j];
      const KDL::Vector v = prismatic[j] ? a : a * (t.p - point[j]);
      out.col(j) << v.x(), v.y(), v.z(), 0.0, 0.0, 0.0;
      if (!prismatic[j]) out.col(j).template tail<3>() << a.x(), a.y(), a.z();
    }
  }

  // Task-space error of the tip at q against target: e = [p_t − p; log(R_t Rᵀ)].
  void tip_error(const double* q, const Pose& target, Eigen::Matrix<double, 6, 1>& e, PoseDistance& d) const {
    Pose pose;
    fk_segments(q, -1, pose);
    e.head<3>() = target.block<3, 1>(0, 3) - pose.block<3, 1>(0, 3);
    const Eigen::Matrix3d r_err = target.block<3, 3>(0, 0) * pose.block<3, 3>(0, 0).transpose();
    const Eigen::AngleAxisd aa(r_err);
    e.tail<3>() = aa.axis() * aa.angle();
    d.position = e.head<3>().norm();
    d.angle = std::abs(aa.angle());
  }

  void clamp(Eigen::VectorXd& q) const { q = q.cwiseMax(lower).cwiseMin(upper); }
};

// A 6×N Jacobian on the stack (N ≤ kMaxDof): what manipulability needs without a heap workspace.
using StackJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof>;

namespace {

// Builds the chain model from a parsed URDF.
std::unique_ptr<RobotModel::Impl> build(const urdf::ModelInterface& urdf, const std::string& base,
                                        const std::string& tip, const std::string& origin) {
  std::vector<std::string> all_links;
  for (const auto& kv : urdf.links_) all_links.push_back(kv.first);
  std::sort(all_links.begin(), all_links.end());
  for (const std::string* which : {&base, &tip}) {
    if (!urdf.getLink(*which)) {
      invalid("unknown link '" + *which + "' in URDF (" + origin + "); its links are " + join_names(all_links));
    }
  }
  if (base == tip) invalid("base and tip are the same link '" + base + "': the chain would have no joints");

  // base must be an ancestor of tip: walk from tip to the root along parent joints.
  bool connected = false;
  for (auto link = urdf.getLink(tip); link; link = link->getParent()) {
    if (link->name == base) {
      connected = true;
      break;
    }
  }
  if (!connected) {
    invalid("links '" + base + "' and '" + tip + "' are not connected by a parent-to-child chain in URDF (" +
            origin + "): '" + base + "' is not an ancestor of '" + tip + "'");
  }

  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(urdf, tree)) invalid("kdl_parser could not build a KDL tree from URDF (" + origin + ")");
  KDL::Chain chain;
  if (!tree.getChain(base, tip, chain)) invalid("KDL found no chain from '" + base + "' to '" + tip + "'");

  if (chain.getNrOfJoints() > static_cast<unsigned>(kMaxDof)) {
    invalid("the chain from '" + base + "' to '" + tip + "' has " + std::to_string(chain.getNrOfJoints()) +
            " moving joints; d2f supports at most " + std::to_string(kMaxDof));
  }
  auto impl = std::make_unique<RobotModel::Impl>(std::move(chain));
  impl->name = urdf.getName();
  impl->base = base;
  impl->tip = tip;
  const int n = impl->dof();
  if (n == 0) invalid("the chain from '" + base + "' to '" + tip + "' has no moving joints");
  impl->lower.resize(n);
  impl->upper.resize(n);
  impl->velocity.resize(n);
  impl->effort.resize(n);

  impl->link_names.push_back(base);
  impl->link_segment.push_back(0);
  int j = 0;
  bool first_joint_seen = false;
  KDL::Frame accumulated = KDL::Frame::Identity();  // at q = 0
  for (unsigned s = 0; s < impl->chain.getNrOfSegments(); ++s) {
    const KDL::Segment& seg = impl->chain.getSegment(s);
    impl->link_names.push_back(seg.getName());
    impl->link_segment.push_back(static_cast<int>(s) + 1);
    const KDL::Joint& joint = seg.getJoint();
    const bool moving = joint.getType() != KDL::Joint::Fixed;
    if (moving) {
      const auto uj = urdf.getJoint(joint.getName());
      D2F_DEMAND(uj != nullptr, "a KDL joint has no URDF joint of the same name");
      impl->joint_names.push_back(joint.getName());
      double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
      double vel = std::numeric_limits<double>::infinity(), eff = std::numeric_limits<double>::infinity();
      if (uj->limits) {
        if (uj->type != urdf::Joint::CONTINUOUS) {
          lo = uj->limits->lower;
          hi = uj->limits->upper;
        }
        vel = uj->limits->velocity;  // > 0 and finite (check_urdf_model)
        eff = uj->limits->effort;
      } else if (uj->type != urdf::Joint::CONTINUOUS) {
        invalid("joint '" + uj->name + "' in URDF (" + origin + ") has no <limit> element");
      }
      if (!(lo <= hi)) {
        std::ostringstream os;
        os << "joint '" << uj->name << "' in URDF (" << origin << ") has lower limit " << lo << " above upper limit " << hi;
        invalid(os.str());
      }
      impl->lower[j] = lo;
      impl->upper[j] = hi;
      impl->velocity[j] = vel;
      impl->effort[j] = eff;
      if (joint.getType() == KDL::Joint::TransAxis || joint.getType() == KDL::Joint::TransX ||
          joint.getType() == KDL::Joint::TransY || joint.getType() == KDL::Joint::TransZ) {
        // A prismatic joint lengthens the arm by at most its travel.
        impl->reach_radius += std::max(std::abs(lo), std::abs(hi));
      }
      ++j;
    }
    // Reach bound (for fast "unreachable"): segment offsets after the first moving joint's origin
    // do not depend on q in length, so ‖p_tip − origin‖ ≤ Σ ‖offset‖.
    const KDL::Frame local = seg.pose(0.0);
    if (moving && !first_joint_seen) {
      first_joint_seen = true;
      const KDL::Vector origin_in_base = accumulated * joint.JointOrigin();
      impl->reach_center = Eigen::Vector3d(origin_in_base.x(), origin_in_base.y(), origin_in_base.z());
      impl->reach_radius += (local.p - joint.JointOrigin()).Norm();
    } else if (first_joint_seen) {
      impl->reach_radius += local.p.Norm();
    }
    accumulated = accumulated * local;
  }
  for (int i = 0; i < static_cast<int>(impl->link_names.size()); ++i) impl->link_lookup[impl->link_names[i]] = i;
  return impl;
}

}  // namespace

RobotModel::RobotModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
RobotModel::RobotModel(const RobotModel& other) = default;
RobotModel& RobotModel::operator=(const RobotModel& other) = default;
RobotModel::RobotModel(RobotModel&& other) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&& other) noexcept = default;
RobotModel::~RobotModel() = default;

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& base, const std::string& tip) {
  const auto urdf = parse_urdf(xml, "from a string");
  return RobotModel(build(*urdf, base, tip, "from a string"));
}

RobotModel RobotModel::from_urdf_file(const std::string& path, const std::string& base, const std::string& tip) {
  std::ifstream in(path, std::ios::binary);
  if (!in) invalid("cannot read URDF file '" + path + "': it does not exist or is not readable");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) invalid("cannot read URDF file '" + path + "': read error");
  const auto urdf = parse_urdf(text.str(), "file '" + path + "'");
  return RobotModel(build(*urdf, base, tip, "file '" + path + "'"));
}

int RobotModel::dof() const { return impl_->dof(); }
const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::base() const { return impl_->base; }
const std::string& RobotModel::tip() const { return impl_->tip; }
const std::vector<std::string>& RobotModel::joint_names() const { return impl_->joint_names; }
const std::vector<std::string>& RobotModel::link_names() const { return impl_->link_names; }
const Eigen::VectorXd& RobotModel::lower() const { return impl_->lower; }
const Eigen::VectorXd& RobotModel::upper() const { return impl_->upper; }
const Eigen::VectorXd& RobotModel::velocity_limits() const { return impl_->velocity; }
const Eigen::VectorXd& RobotModel::effort_limits() const { return impl_->effort; }

bool RobotModel::joint_is_prismatic(int joint) const {
  if (joint < 0 || joint >= dof()) {
    invalid("joint index " + std::to_string(joint) + " is out of range [0, " + std::to_string(dof()) + ")");
  }
  return impl_->prismatic[joint] != 0;
}

bool RobotModel::within_limits(const Eigen::Ref<const Eigen::VectorXd>& q, double tolerance) const {
  check_finite_vector(q, dof(), "q");
  for (int i = 0; i < dof(); ++i) {
    if (q[i] < impl_->lower[i] - tolerance || q[i] > impl_->upper[i] + tolerance) return false;
  }
  return true;
}

int RobotModel::link_index(const std::string& link) const {
  const auto it = impl_->link_lookup.find(link);
  if (it == impl_->link_lookup.end()) {
    invalid("link '" + link + "' is not on the chain '" + impl_->base + "' → '" + impl_->tip + "'; its links are " +
            join_names(impl_->link_names));
  }
  return it->second;
}

Pose RobotModel::fk(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_finite_vector(q, dof(), "q");
  Pose pose;
  impl_->fk_segments(q.data(), -1, pose);
  return pose;
}

Pose RobotModel::fk_link(const Eigen::Ref<const Eigen::VectorXd>& q, const std::string& link) const {
  Pose pose;
  fk_link(q, link_index(link), pose);
  return pose;
}

void RobotModel::fk_link(const Eigen::Ref<const Eigen::VectorXd>& q, int link_index, Pose& pose) const {
  check_finite_vector(q, dof(), "q");
  if (link_index < 0 || link_index >= static_cast<int>(impl_->link_names.size())) {
    invalid("link index " + std::to_string(link_index) + " is out of range [0, " +
            std::to_string(impl_->link_names.size()) + ")");
  }
  impl_->fk_segments(q.data(), impl_->link_segment[link_index], pose);
}

Jacobian RobotModel::jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Jacobian j(6, dof());
  jacobian(q, j);
  return j;
}

void RobotModel::jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Jacobian& jacobian) const {
  Pose unused;
  fk_jacobian(q, unused, jacobian);
}

void RobotModel::fk_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Pose& pose, Jacobian& jacobian) const {
  check_finite_vector(q, dof(), "q");
  if (jacobian.cols() != dof()) jacobian.resize(6, dof());
  impl_->fk_jacobian(q.data(), pose, jacobian);
}

double RobotModel::manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_finite_vector(q, dof(), "q");
  StackJacobian j(6, dof());
  Pose pose;
  impl_->fk_jacobian(q.data(), pose, j);
  Eigen::Matrix<double, 6, 6> jjt;
  jjt.noalias() = j * j.transpose();
  return std::sqrt(std::max(0.0, jjt.determinant()));
}

double RobotModel::manipulability_translational(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_finite_vector(q, dof(), "q");
  StackJacobian j(6, dof());
  Pose pose;
  impl_->fk_jacobian(q.data(), pose, j);
  Eigen::Matrix3d jjt;
  jjt.noalias() = j.topRows<3>() * j.topRows<3>().transpose();
  return std::sqrt(std::max(0.0, jjt.determinant()));
}

PoseDistance pose_distance(const Pose& a, const Pose& b) {
  PoseDistance d;
  d.position = (a.block<3, 1>(0, 3) - b.block<3, 1>(0, 3)).norm();
  const Eigen::Matrix3d r = a.block<3, 3>(0, 0) * b.block<3, 3>(0, 0).transpose();
  // Angle from the trace, clamped against rounding; accurate enough near 0 through acos of a cosine
  // computed from the skew part as well.
  const double cos_angle = std::clamp((r.trace() - 1.0) * 0.5, -1.0, 1.0);
  const double sin_angle = 0.5 * Eigen::Vector3d(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1)).norm();
  d.angle = std::atan2(sin_angle, cos_angle);
  return d;
}

RobotData::RobotData(const RobotModel& model)
    : jac(6, model.dof()), q_trial(model.dof()), dq(model.dof()), q_iter(model.dof()) {}

IkResult RobotModel::ik(const Pose& target, const Eigen::Ref<const Eigen::VectorXd>& q_seed,
                        const IkOptions& options) const {
  RobotData data(*this);
  IkResult result;
  ik(target, q_seed, options, data, result);
  return result;
}

IkStatus RobotModel::ik(const Pose& target, const Eigen::Ref<const Eigen::VectorXd>& q_seed, const IkOptions& options,
                        RobotData& data, IkResult& result) const {
  // Validate everything before any solve (docs/style.rst 11).
  check_finite(target, "target");
  const Eigen::Matrix3d r = target.block<3, 3>(0, 0);
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0.0 ||
      (target.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    invalid("target must be a rigid 4x4 transform (orthonormal rotation with det +1, last row [0 0 0 1])");
  }
  check_finite_vector(q_seed, dof(), "q_seed");
  if (options.max_iterations < 1) invalid("IkOptions.max_iterations must be >= 1, got " + std::to_string(options.max_iterations));
  if (options.max_restarts < 0) invalid("IkOptions.max_restarts must be >= 0, got " + std::to_string(options.max_restarts));
  if (!(options.position_tolerance > 0.0) || !(options.orientation_tolerance > 0.0)) {
    invalid("IkOptions tolerances must be positive");
  }
  if (data.dof() != dof()) {
    invalid("RobotData is sized for " + std::to_string(data.dof()) + " joints but the model has " + std::to_string(dof()));
  }

  const Impl& m = *impl_;
  const int n = dof();
  result.status = IkStatus::kNotConverged;
  result.iterations = 0;
  result.restarts = 0;
  if (result.q.size() != n) result.q.resize(n);
  result.q = q_seed.cwiseMax(m.lower).cwiseMin(m.upper);

  // Outside the reach sphere no configuration can help: say so at once.
  const double reach = (target.block<3, 1>(0, 3) - m.reach_center).norm();
  if (reach > m.reach_radius + options.position_tolerance) {
    Eigen::Matrix<double, 6, 1> e;
    PoseDistance d;
    m.tip_error(result.q.data(), target, e, d);
    result.status = IkStatus::kUnreachable;
    result.position_error = d.position;
    result.orientation_error = d.angle;
    return result.status;
  }

  auto converged = [&](const PoseDistance& d) {
    return d.position <= options.position_tolerance && d.angle <= options.orientation_tolerance;
  };
  auto score = [](const PoseDistance& d) { return d.position + 0.1 * d.angle; };

  std::mt19937_64 rng(options.seed);
  PoseDistance best{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Eigen::VectorXd& q = data.q_iter;  // current iterate of this attempt
  Eigen::Matrix<double, 6, 1> e, e_trial;
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 1> y;
  Pose pose;

  for (int attempt = 0; attempt <= options.max_restarts; ++attempt) {
    if (attempt == 0) {
      q = result.q;
    } else {
      ++result.restarts;
      for (int i = 0; i < n; ++i) {
        const double lo = std::isfinite(m.lower[i]) ? m.lower[i] : -M_PI;
        const double hi = std::isfinite(m.upper[i]) ? m.upper[i] : M_PI;
        q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
    }
    PoseDistance d;
    m.tip_error(q.data(), target, e, d);
    double lambda = 1e-3;
    for (int it = 0; it < options.max_iterations && !converged(d); ++it) {
      ++result.iterations;
      // Damped least squares step: dq = Jᵀ (J Jᵀ + λ I)⁻¹ e, then projection onto the limits.
      m.fk_jacobian(q.data(), pose, data.jac);
      a.noalias() = data.jac * data.jac.transpose();
      a.diagonal().array() += lambda;
      y = a.ldlt().solve(e);
      data.dq.noalias() = data.jac.transpose() * y;
      data.q_trial = q + data.dq;
      m.clamp(data.q_trial);
      PoseDistance d_trial;
      m.tip_error(data.q_trial.data(), target, e_trial, d_trial);
      if (e_trial.squaredNorm() < e.squaredNorm()) {
        q = data.q_trial;
        e = e_trial;
        d = d_trial;
        lambda = std::max(lambda * 0.1, 1e-9);
      } else {
        lambda *= 10.0;
        if (lambda > 1e6) break;  // stalled: a limit or a singularity blocks progress from here
      }
    }
    if (score(d) < score(best)) {
      best = d;
      result.q = q;
    }
    if (converged(d)) {
      result.status = IkStatus::kConverged;
      break;
    }
  }
  result.position_error = best.position;
  result.orientation_error = best.angle;
  return result.status;
}

}  // namespace d2f::kin

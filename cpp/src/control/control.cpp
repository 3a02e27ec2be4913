// The C face of d2f's controller support: trajectory files, sampling, joint impedance, watchdog and
// the single-producer single-consumer plan hand-over. Nothing here throws across the C boundary.
#include <d2f/control.h>
#include <d2f/spline/joint_trajectory.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <new>
#include <string>
#include <vector>

struct d2f_trajectory {
  d2f::spline::JointTrajectory spline;
  std::vector<double> lower, upper;  // dof each; ±inf for none
  bool has_pull = false;             // version 2 of the file: a compliant pull about a joint
  d2f_pull pull{};
};

namespace {

constexpr char kMagic[8] = {'D', '2', 'F', 'T', 'R', 'A', 'J', '\0'};
constexpr std::uint32_t kVersion = 1;      // a joint trajectory
constexpr std::uint32_t kVersionPull = 2;  // and a pull (d2f_pull)
constexpr std::size_t kPullDoubles = 3 + 3 + 16 + 3 + 6 + 6 + 4;  // + torque_limit[dof]

// A pull's doubles in the file's order (d2f_trajectory_save's layout), each as (pointer, count): the
// one list both the reader and the writer walk. `Pull` is d2f_pull or const d2f_pull.
template <class Pull, class F>
void pull_fields(Pull& p, std::size_t dof, F&& f) {
  f(p.axis, 3);
  f(p.origin, 3);
  f(p.grasp, 16);
  f(&p.q_start, 1);
  f(&p.q_goal, 1);
  f(&p.lead, 1);
  f(p.gains.stiffness, 6);
  f(p.gains.damping, 6);
  f(&p.gains.force_limit, 1);
  f(&p.gains.moment_limit, 1);
  f(&p.gains.nullspace_stiffness, 1);
  f(&p.gains.nullspace_damping, 1);
  f(p.gains.torque_limit, dof);
}
constexpr std::size_t kHeader = 8 + 4 + 4 + 8;

// CRC-32 (IEEE 802.3, reflected 0xEDB88320), as zlib.crc32.
constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kCrcTable = make_crc_table();

std::uint32_t crc32(const unsigned char* data, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void set_error(d2f_error* err, d2f_status status, const std::string& message) {
  if (err == nullptr) return;
  err->status = status;
  std::snprintf(err->message, sizeof(err->message), "%s", message.c_str());
}

bool all_finite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// Builds the C object from a spline and optional limits; validates the limits.
d2f_trajectory* make(d2f::spline::JointTrajectory spline, std::size_t dof, const double* lower, const double* upper,
                     d2f_error* err) {
  auto* t = new (std::nothrow) d2f_trajectory;
  if (t == nullptr) {
    set_error(err, D2F_ERR_INVALID, "out of memory");
    return nullptr;
  }
  t->spline = std::move(spline);
  t->lower.assign(dof, -std::numeric_limits<double>::infinity());
  t->upper.assign(dof, std::numeric_limits<double>::infinity());
  for (std::size_t j = 0; j < dof; ++j) {
    if (lower != nullptr) t->lower[j] = lower[j];
    if (upper != nullptr) t->upper[j] = upper[j];
    if (std::isnan(t->lower[j]) || std::isnan(t->upper[j]) || t->lower[j] > t->upper[j]) {
      set_error(err, D2F_ERR_INVALID, "joint " + std::to_string(j) + ": lower limit must not exceed upper limit (nor be NaN)");
      delete t;
      return nullptr;
    }
    // ±inf means "no limit"; a finite limit must lie within the position bound.
    if ((std::isfinite(t->lower[j]) && std::abs(t->lower[j]) > D2F_MAX_POSITION) ||
        (std::isfinite(t->upper[j]) && std::abs(t->upper[j]) > D2F_MAX_POSITION) || t->lower[j] == INFINITY ||
        t->upper[j] == -INFINITY) {
      set_error(err, D2F_ERR_INVALID, "joint " + std::to_string(j) + ": a position limit is beyond |limit| <= 1e6 (use +-inf for none)");
      delete t;
      return nullptr;
    }
  }
  if (err != nullptr) set_error(err, D2F_OK, "");
  return t;
}

bool check_sizes(std::size_t count, std::size_t dof, d2f_error* err) {
  if (count == 0 || dof == 0 || dof > D2F_MAX_DOF) {
    set_error(err, D2F_ERR_SIZE, "need count >= 1 and 1 <= dof <= " + std::to_string(D2F_MAX_DOF) + ", got count " +
                                     std::to_string(count) + ", dof " + std::to_string(dof));
    return false;
  }
  return true;
}

}  // namespace

extern "C" {

const char* d2f_status_name(d2f_status status) {
  switch (status) {
    case D2F_OK: return "D2F_OK";
    case D2F_CLAMPED: return "D2F_CLAMPED";
    case D2F_ERR_NULL: return "D2F_ERR_NULL";
    case D2F_ERR_NOT_FINITE: return "D2F_ERR_NOT_FINITE";
    case D2F_ERR_SIZE: return "D2F_ERR_SIZE";
    case D2F_ERR_FILE: return "D2F_ERR_FILE";
    case D2F_ERR_FORMAT: return "D2F_ERR_FORMAT";
    case D2F_ERR_STALE: return "D2F_ERR_STALE";
    case D2F_ERR_INVALID: return "D2F_ERR_INVALID";
    case D2F_ERR_BUSY: return "D2F_ERR_BUSY";
    case D2F_ERR_START: return "D2F_ERR_START";
  }
  return "D2F_UNKNOWN_STATUS";
}

d2f_trajectory* d2f_trajectory_from_arrays(size_t count, size_t dof, const double* times, const double* positions,
                                           const double* lower, const double* upper, d2f_error* err) {
  if (times == nullptr || positions == nullptr) {
    set_error(err, D2F_ERR_NULL, "times and positions must not be NULL");
    return nullptr;
  }
  if (!check_sizes(count, dof, err)) return nullptr;
  if (count > (std::size_t{1} << 24)) {
    set_error(err, D2F_ERR_SIZE, "too many waypoints: " + std::to_string(count) + " (at most 16777216)");
    return nullptr;
  }
  if (!all_finite(times, count) || !all_finite(positions, count * dof)) {
    set_error(err, D2F_ERR_NOT_FINITE, "times and positions must be finite");
    return nullptr;
  }
  static_assert(D2F_MIN_TIME_STEP == d2f::spline::JointTrajectory::kMinTimeStep &&
                    D2F_MAX_TIME == d2f::spline::JointTrajectory::kMaxTime &&
                    D2F_MAX_POSITION == d2f::spline::JointTrajectory::kMaxPosition,
                "control.h states the spline's bounds");
  try {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const Eigen::VectorXd> t(times, static_cast<Eigen::Index>(count));
    const Eigen::Map<const RowMajor> q(positions, static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(dof));
    return make(d2f::spline::JointTrajectory(t, q), dof, lower, upper, err);
  } catch (const std::exception& e) {
    set_error(err, D2F_ERR_INVALID, e.what());
  } catch (...) {
    set_error(err, D2F_ERR_INVALID, "unknown error");
  }
  return nullptr;
}

d2f_trajectory* d2f_trajectory_from_waypoints(size_t count, size_t dof, const double* positions,
                                              const double* velocity_limits, const double* acceleration_limits,
                                              const double* lower, const double* upper, d2f_error* err) {
  if (positions == nullptr || velocity_limits == nullptr || acceleration_limits == nullptr) {
    set_error(err, D2F_ERR_NULL, "positions and the velocity/acceleration limits must not be NULL");
    return nullptr;
  }
  if (!check_sizes(count, dof, err)) return nullptr;
  if (count > (std::size_t{1} << 24)) {
    set_error(err, D2F_ERR_SIZE, "too many waypoints: " + std::to_string(count) + " (at most 16777216)");
    return nullptr;
  }
  if (!all_finite(positions, count * dof) || !all_finite(velocity_limits, dof) || !all_finite(acceleration_limits, dof)) {
    set_error(err, D2F_ERR_NOT_FINITE, "positions and the velocity/acceleration limits must be finite");
    return nullptr;
  }
  try {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const RowMajor> q(positions, static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(dof));
    const Eigen::Map<const Eigen::VectorXd> v(velocity_limits, static_cast<Eigen::Index>(dof));
    const Eigen::Map<const Eigen::VectorXd> a(acceleration_limits, static_cast<Eigen::Index>(dof));
    return make(d2f::spline::JointTrajectory::time_parameterize(q, v, a), dof, lower, upper, err);
  } catch (const std::exception& e) {
    set_error(err, D2F_ERR_INVALID, e.what());
  } catch (...) {
    set_error(err, D2F_ERR_INVALID, "unknown error");
  }
  return nullptr;
}

d2f_trajectory* d2f_trajectory_load(const char* path, d2f_error* err) {
  if (path == nullptr) {
    set_error(err, D2F_ERR_NULL, "path must not be NULL");
    return nullptr;
  }
  std::vector<unsigned char> bytes;
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      set_error(err, D2F_ERR_FILE, std::string("cannot open trajectory file '") + path + "'");
      return nullptr;
    }
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (...) {
    set_error(err, D2F_ERR_FILE, std::string("cannot read trajectory file '") + path + "'");
    return nullptr;
  }
  const std::string where = std::string("trajectory file '") + path + "'";
  if (bytes.size() < kHeader + 4 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    set_error(err, D2F_ERR_FORMAT, where + " is not a d2f trajectory (bad magic or too short)");
    return nullptr;
  }
  std::uint32_t version, dof32;
  std::uint64_t count;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&dof32, bytes.data() + 12, 4);
  std::memcpy(&count, bytes.data() + 16, 8);
  if (version != kVersion && version != kVersionPull) {
    set_error(err, D2F_ERR_FORMAT, where + " has version " + std::to_string(version) + ", expected 1 or 2");
    return nullptr;
  }
  if (dof32 == 0 || dof32 > D2F_MAX_DOF || count == 0 || count > (1u << 24)) {
    set_error(err, D2F_ERR_FORMAT, where + " has implausible sizes (dof " + std::to_string(dof32) + ", count " +
                                       std::to_string(count) + ")");
    return nullptr;
  }
  const std::size_t dof = dof32;
  const std::size_t doubles = count + count * dof + 2 * dof;
  const std::size_t pull_bytes = version == kVersionPull ? 4 + 8 * (kPullDoubles + dof) : 0;
  const std::size_t expected = kHeader + 8 * doubles + pull_bytes + 4;
  if (bytes.size() != expected) {
    set_error(err, D2F_ERR_FORMAT, where + " is truncated or has trailing bytes: " + std::to_string(bytes.size()) +
                                       " bytes, expected " + std::to_string(expected));
    return nullptr;
  }
  std::uint32_t stored;
  std::memcpy(&stored, bytes.data() + expected - 4, 4);
  if (crc32(bytes.data(), expected - 4) != stored) {
    set_error(err, D2F_ERR_FORMAT, where + " is corrupt (CRC-32 mismatch)");
    return nullptr;
  }
  std::vector<double> values(doubles);
  std::memcpy(values.data(), bytes.data() + kHeader, 8 * doubles);
  const double* times = values.data();
  const double* positions = times + count;
  const double* lower = positions + count * dof;
  const double* upper = lower + dof;
  d2f_trajectory* traj = d2f_trajectory_from_arrays(count, dof, times, positions, lower, upper, err);
  if (traj == nullptr || version != kVersionPull) return traj;
  d2f_pull pull{};
  std::uint32_t kind;
  const unsigned char* at = bytes.data() + kHeader + 8 * doubles;
  std::memcpy(&kind, at, 4);
  std::vector<double> v(kPullDoubles + dof);
  std::memcpy(v.data(), at + 4, 8 * v.size());
  pull.kind = static_cast<int>(kind);
  const double* x = v.data();
  pull_fields(pull, dof, [&x](double* dst, std::size_t n) {
    std::memcpy(dst, x, 8 * n);
    x += n;
  });
  pull.gains.dof = dof;
  d2f_error why{};
  if (d2f_pull_check(&pull, &why) != D2F_OK) {
    set_error(err, D2F_ERR_FORMAT, where + ": its pull is refused: " + why.message);
    d2f_trajectory_free(traj);
    return nullptr;
  }
  traj->has_pull = true;
  traj->pull = pull;
  return traj;
}

d2f_status d2f_trajectory_save(const d2f_trajectory* traj, const char* path, d2f_error* err) {
  if (traj == nullptr || path == nullptr) {
    set_error(err, D2F_ERR_NULL, "trajectory and path must not be NULL");
    return D2F_ERR_NULL;
  }
  const std::size_t dof = static_cast<std::size_t>(traj->spline.dof());
  const std::uint64_t count = static_cast<std::uint64_t>(traj->spline.waypoints());
  std::vector<unsigned char> bytes(kHeader);
  std::memcpy(bytes.data(), kMagic, 8);
  const std::uint32_t version = traj->has_pull ? kVersionPull : kVersion, dof32 = static_cast<std::uint32_t>(dof);
  std::memcpy(bytes.data() + 8, &version, 4);
  std::memcpy(bytes.data() + 12, &dof32, 4);
  std::memcpy(bytes.data() + 16, &count, 8);
  auto put = [&bytes](const double* v, std::size_t n) {
    const auto* p = reinterpret_cast<const unsigned char*>(v);
    bytes.insert(bytes.end(), p, p + 8 * n);
  };
  put(traj->spline.times().data(), count);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> q = traj->spline.positions();
  put(q.data(), count * dof);
  put(traj->lower.data(), dof);
  put(traj->upper.data(), dof);
  if (traj->has_pull) {
    const d2f_pull& p = traj->pull;
    const std::uint32_t kind = static_cast<std::uint32_t>(p.kind);
    const auto* k = reinterpret_cast<const unsigned char*>(&kind);
    bytes.insert(bytes.end(), k, k + 4);
    pull_fields(p, dof, put);
  }
  const std::uint32_t crc = crc32(bytes.data(), bytes.size());
  bytes.resize(bytes.size() + 4);
  std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);

  const std::string tmp = std::string(path) + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      std::remove(tmp.c_str());
      set_error(err, D2F_ERR_FILE, "cannot write '" + tmp + "'");
      return D2F_ERR_FILE;
    }
  }
  if (std::rename(tmp.c_str(), path) != 0) {
    std::remove(tmp.c_str());
    set_error(err, D2F_ERR_FILE, std::string("cannot rename '") + tmp + "' to '" + path + "'");
    return D2F_ERR_FILE;
  }
  set_error(err, D2F_OK, "");
  return D2F_OK;
}

d2f_status d2f_trajectory_sample(const d2f_trajectory* traj, double t, double* q_out, double* qd_out,
                                 double* qdd_out) {
  if (traj == nullptr) return D2F_ERR_NULL;
  if (!std::isfinite(t)) return D2F_ERR_NOT_FINITE;
  double q[D2F_MAX_DOF], qd[D2F_MAX_DOF], qdd[D2F_MAX_DOF];
  if (!traj->spline.sample(t, q, qd, qdd)) return D2F_ERR_NOT_FINITE;
  d2f_status status = D2F_OK;
  const int dof = traj->spline.dof();
  for (int j = 0; j < dof; ++j) {
    // A NaN fails both comparisons of a clamp: refuse it first (the spline's checks rule it out).
    if (!std::isfinite(q[j]) || !std::isfinite(qd[j]) || !std::isfinite(qdd[j])) return D2F_ERR_NOT_FINITE;
    if (q[j] < traj->lower[j]) {
      q[j] = traj->lower[j];
      status = D2F_CLAMPED;
    } else if (q[j] > traj->upper[j]) {
      q[j] = traj->upper[j];
      status = D2F_CLAMPED;
    }
  }
  const std::size_t bytes = static_cast<std::size_t>(dof) * sizeof(double);
  if (q_out != nullptr) std::memcpy(q_out, q, bytes);
  if (qd_out != nullptr) std::memcpy(qd_out, qd, bytes);
  if (qdd_out != nullptr) std::memcpy(qdd_out, qdd, bytes);
  return status;
}

d2f_status d2f_trajectory_check_start(const d2f_trajectory* traj, const double* q, double tolerance, double* worst) {
  if (traj == nullptr || q == nullptr) return D2F_ERR_NULL;
  if (!std::isfinite(tolerance) || !(tolerance >= 0.0)) return D2F_ERR_INVALID;
  const int dof = traj->spline.dof();
  if (!all_finite(q, static_cast<std::size_t>(dof))) return D2F_ERR_NOT_FINITE;
  double start[D2F_MAX_DOF];
  const d2f_status s = d2f_trajectory_sample(traj, traj->spline.times()[0], start, nullptr, nullptr);
  if (s < 0) return s;
  double far = 0.0;
  for (int j = 0; j < dof; ++j) far = std::max(far, std::abs(start[j] - q[j]));
  if (worst != nullptr) *worst = far;
  return far > tolerance ? D2F_ERR_START : D2F_OK;
}

double d2f_trajectory_duration(const d2f_trajectory* traj) {
  return traj == nullptr ? std::numeric_limits<double>::quiet_NaN() : traj->spline.duration();
}

size_t d2f_trajectory_dof(const d2f_trajectory* traj) {
  return traj == nullptr ? 0 : static_cast<size_t>(traj->spline.dof());
}

void d2f_trajectory_free(d2f_trajectory* traj) { delete traj; }

d2f_status d2f_impedance_torque(const d2f_impedance* g, const double* q, const double* qd, const double* q_d,
                                const double* qd_d, double* tau_out) {
  if (g == nullptr || q == nullptr || qd == nullptr || q_d == nullptr || qd_d == nullptr || tau_out == nullptr) {
    return D2F_ERR_NULL;
  }
  const std::size_t n = g->dof;
  if (n == 0 || n > D2F_MAX_DOF) return D2F_ERR_SIZE;
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(q[j]) || !std::isfinite(qd[j]) || !std::isfinite(q_d[j]) || !std::isfinite(qd_d[j])) {
      return D2F_ERR_NOT_FINITE;
    }
    // A clamp at inf (or NaN) clamps nothing: every gain and limit must be finite.
    if (!(g->stiffness[j] >= 0) || !(g->damping[j] >= 0) || !(g->torque_limit[j] > 0) || !(g->velocity_limit[j] > 0) ||
        !std::isfinite(g->stiffness[j]) || !std::isfinite(g->damping[j]) || !std::isfinite(g->torque_limit[j]) ||
        !std::isfinite(g->velocity_limit[j])) {
      return D2F_ERR_INVALID;
    }
  }
  d2f_status status = D2F_OK;
  double tau[D2F_MAX_DOF];
  for (std::size_t j = 0; j < n; ++j) {
    double v_d = qd_d[j];
    if (std::abs(v_d) > g->velocity_limit[j]) {
      v_d = std::copysign(g->velocity_limit[j], v_d);
      status = D2F_CLAMPED;
    }
    double t = g->stiffness[j] * (q_d[j] - q[j]) + g->damping[j] * (v_d - qd[j]);
    if (std::abs(t) > g->torque_limit[j]) {
      t = std::copysign(g->torque_limit[j], t);
      status = D2F_CLAMPED;
    }
    if (!std::isfinite(t)) return D2F_ERR_NOT_FINITE;  // inf · 0 of huge errors: no torque to send
    tau[j] = t;
  }
  std::memcpy(tau_out, tau, n * sizeof(double));
  return status;
}

extern "C++" {
namespace {

// One reason into `why` without allocating (snprintf into the fixed buffer).
template <typename... Args>
d2f_status cart_reason(d2f_error* why, d2f_status status, const char* format, Args... args) {
  if (why != nullptr) {
    why->status = status;
    std::snprintf(why->message, sizeof(why->message), format, args...);
  }
  return status;
}

bool in_range(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace
}  // extern "C++"

d2f_status d2f_cartesian_impedance_check(const d2f_cartesian_impedance* g, d2f_error* why) {
  if (g == nullptr) return cart_reason(why, D2F_ERR_NULL, "%s", "the Cartesian impedance gains are NULL");
  if (g->dof == 0 || g->dof > D2F_MAX_DOF)
    return cart_reason(why, D2F_ERR_SIZE, "need 1 <= dof <= %d, got %zu", D2F_MAX_DOF, g->dof);
  for (int i = 0; i < 6; ++i) {
    const double hi = i < 3 ? D2F_MAX_CART_STIFFNESS : D2F_MAX_CART_ROT_STIFFNESS;
    if (!in_range(g->stiffness[i], 0.0, hi))
      return cart_reason(why, D2F_ERR_INVALID, "stiffness[%d] = %g is outside [0, %g] %s", i, g->stiffness[i], hi,
                         i < 3 ? "N/m" : "N m/rad");
    if (!in_range(g->damping[i], 0.0, 1e6))
      return cart_reason(why, D2F_ERR_INVALID, "damping[%d] = %g is not finite and >= 0", i, g->damping[i]);
  }
  if (!in_range(g->force_limit, 1e-9, D2F_MAX_CART_FORCE))
    return cart_reason(why, D2F_ERR_INVALID, "force_limit = %g N is outside (0, %g]", g->force_limit, D2F_MAX_CART_FORCE);
  if (!in_range(g->moment_limit, 1e-9, D2F_MAX_CART_MOMENT))
    return cart_reason(why, D2F_ERR_INVALID, "moment_limit = %g N m is outside (0, %g]", g->moment_limit, D2F_MAX_CART_MOMENT);
  if (!in_range(g->nullspace_stiffness, 0.0, 1e6) || !in_range(g->nullspace_damping, 0.0, 1e6))
    return cart_reason(why, D2F_ERR_INVALID, "nullspace gains (%g, %g) must be finite and >= 0", g->nullspace_stiffness,
                       g->nullspace_damping);
  for (std::size_t j = 0; j < g->dof; ++j) {
    if (!in_range(g->torque_limit[j], 1e-9, 1e6))
      return cart_reason(why, D2F_ERR_INVALID, "torque_limit[%zu] = %g must be finite and > 0", j, g->torque_limit[j]);
  }
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(g->frame);
  const double det = R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) - R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
                     R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
  if (!R.allFinite() || !((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6) || !(det > 0.0))
    return cart_reason(why, D2F_ERR_INVALID, "%s", "frame is not a rotation matrix (orthonormal, det +1)");
  return D2F_OK;
}

d2f_status d2f_cartesian_impedance_torque(const d2f_cartesian_impedance* g, const double* jacobian,
                                          const double* pose_error, const double* twist_error, const double* q,
                                          const double* qd, const double* q_null, double* tau_out) {
  if (g == nullptr || jacobian == nullptr || pose_error == nullptr || twist_error == nullptr || q == nullptr ||
      qd == nullptr || q_null == nullptr || tau_out == nullptr)
    return D2F_ERR_NULL;
  const d2f_status valid = d2f_cartesian_impedance_check(g, nullptr);
  if (valid != D2F_OK) return valid;
  const std::size_t n = g->dof;
  if (!all_finite(jacobian, 6 * n) || !all_finite(pose_error, 6) || !all_finite(twist_error, 6) || !all_finite(q, n) ||
      !all_finite(qd, n) || !all_finite(q_null, n))
    return D2F_ERR_NOT_FINITE;
  using Mat6N = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor, 6, D2F_MAX_DOF>;
  using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, D2F_MAX_DOF, 1>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(g->frame);
  const Eigen::Map<const Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>> Jmap(jacobian, 6, static_cast<Eigen::Index>(n));
  const Mat6N J = Jmap;  // fixed-capacity storage: no heap
  const Eigen::Map<const Vec6> e(pose_error), de(twist_error);
  const Eigen::Map<const Vec6> K(g->stiffness), D(g->damping);
  d2f_status status = D2F_OK;
  // The wrench in the task frame, then in the base frame; its force and moment clamped by norm.
  Vec6 F;
  for (int b = 0; b < 2; ++b) {
    const Eigen::Vector3d et = R.transpose() * e.segment<3>(3 * b), dt = R.transpose() * de.segment<3>(3 * b);
    const Eigen::Vector3d ft = K.segment<3>(3 * b).cwiseProduct(et) + D.segment<3>(3 * b).cwiseProduct(dt);
    Eigen::Vector3d f = R * ft;
    const double limit = b == 0 ? g->force_limit : g->moment_limit, norm = f.norm();
    if (norm > limit) {
      f *= limit / norm;
      status = D2F_CLAMPED;
    }
    F.segment<3>(3 * b) = f;
  }
  VecN tau = J.transpose() * F;
  if (g->nullspace_stiffness > 0.0 || g->nullspace_damping > 0.0) {
    const Eigen::Map<const VecN> qm(q, static_cast<Eigen::Index>(n)), qdm(qd, static_cast<Eigen::Index>(n)),
        qn(q_null, static_cast<Eigen::Index>(n));
    const VecN t0 = g->nullspace_stiffness * (qn - qm) - g->nullspace_damping * qdm;
    // (I − Jᵀ (J Jᵀ + λ I)⁻¹ J) t0: the posture torque without its part along the task's wrench space
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
    const Vec6 y = A.ldlt().solve(J * t0);
    tau += t0 - J.transpose() * y;
  }
  for (std::size_t j = 0; j < n; ++j) {
    double t = tau[static_cast<Eigen::Index>(j)];
    if (!std::isfinite(t)) return D2F_ERR_NOT_FINITE;
    if (std::abs(t) > g->torque_limit[j]) {
      t = std::copysign(g->torque_limit[j], t);
      status = D2F_CLAMPED;
    }
    tau[static_cast<Eigen::Index>(j)] = t;
  }
  for (std::size_t j = 0; j < n; ++j) tau_out[j] = tau[static_cast<Eigen::Index>(j)];
  return status;
}

d2f_status d2f_watchdog_init(d2f_watchdog* w, double timeout) {
  if (w == nullptr) return D2F_ERR_NULL;
  if (!std::isfinite(timeout) || !(timeout > 0)) return D2F_ERR_INVALID;
  w->timeout = timeout;
  w->last_feed = 0.0;
  w->fed = 0;
  return D2F_OK;
}

d2f_status d2f_watchdog_feed(d2f_watchdog* w, double now) {
  if (w == nullptr) return D2F_ERR_NULL;
  if (!std::isfinite(now)) return D2F_ERR_NOT_FINITE;
  w->last_feed = now;
  w->fed = 1;
  return D2F_OK;
}

d2f_status d2f_watchdog_check(const d2f_watchdog* w, double now) {
  if (w == nullptr) return D2F_ERR_NULL;
  if (!std::isfinite(now)) return D2F_ERR_NOT_FINITE;
  if (!w->fed || now - w->last_feed > w->timeout || now < w->last_feed) return D2F_ERR_STALE;
  return D2F_OK;
}

}  // extern "C"

// Lock-free single-producer single-consumer hand-over. `pending` carries a new plan to the consumer,
// `retired` carries the replaced one back. The consumer switches only when `retired` is empty, so it
// never frees (free may lock) and never loses a plan.
struct d2f_slot {
  std::atomic<d2f_trajectory*> pending{nullptr};
  std::atomic<d2f_trajectory*> retired{nullptr};
  d2f_trajectory* active = nullptr;  // consumer-owned
};
static_assert(std::atomic<d2f_trajectory*>::is_always_lock_free, "the plan hand-over needs lock-free pointers");

extern "C" {

d2f_slot* d2f_slot_create(void) { return new (std::nothrow) d2f_slot; }

void d2f_slot_collect(d2f_slot* slot) {
  if (slot == nullptr) return;
  d2f_trajectory_free(slot->retired.exchange(nullptr, std::memory_order_acq_rel));
}

d2f_status d2f_slot_publish(d2f_slot* slot, d2f_trajectory* traj) {
  if (slot == nullptr || traj == nullptr) return D2F_ERR_NULL;
  d2f_trajectory_free(slot->pending.exchange(traj, std::memory_order_acq_rel));
  d2f_slot_collect(slot);
  return D2F_OK;
}

int d2f_slot_update(d2f_slot* slot) {
  if (slot == nullptr) return 0;
  if (slot->pending.load(std::memory_order_acquire) == nullptr) return 0;
  if (slot->retired.load(std::memory_order_acquire) != nullptr) return 0;  // wait for the producer to collect
  d2f_trajectory* next = slot->pending.exchange(nullptr, std::memory_order_acq_rel);
  if (next == nullptr) return 0;
  if (slot->active != nullptr) slot->retired.store(slot->active, std::memory_order_release);
  slot->active = next;
  return 1;
}

const d2f_trajectory* d2f_slot_active(const d2f_slot* slot) { return slot == nullptr ? nullptr : slot->active; }

void d2f_slot_destroy(d2f_slot* slot) {
  if (slot == nullptr) return;
  d2f_trajectory_free(slot->pending.exchange(nullptr));
  d2f_trajectory_free(slot->retired.exchange(nullptr));
  d2f_trajectory_free(slot->active);
  delete slot;
}

}  // extern "C"

// ---- a compliant pull about a joint ----------------------------------------------------------------

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Mat4R = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

// The part's motion by s about (along) the joint: R, t of x -> R x + t (Rodrigues).
void joint_motion(const d2f_pull& p, double s, Mat3& R, Vec3& t) {
  const Vec3 a = Eigen::Map<const Vec3>(p.axis).normalized();
  if (p.kind == D2F_JOINT_PRISMATIC) {
    R.setIdentity();
    t = s * a;
    return;
  }
  R = Eigen::AngleAxisd(s, a).toRotationMatrix();
  const Vec3 o = Eigen::Map<const Vec3>(p.origin);
  t = o - R * o;
}

// Columns: along the motion at x, across it (radial or sideways), along the axis (d2f.tasks.compliant's frame).
Mat3 motion_frame(const d2f_pull& p, const Vec3& x) {
  const Vec3 a = Eigen::Map<const Vec3>(p.axis).normalized();
  Mat3 F;
  if (p.kind == D2F_JOINT_REVOLUTE) {
    Vec3 radial = x - Eigen::Map<const Vec3>(p.origin);
    radial -= radial.dot(a) * a;
    const double nr = radial.norm();
    radial = nr > 1e-6 ? Vec3(radial / nr) : Vec3(a.cross(Vec3::UnitX()));
    const Vec3 t = a.cross(radial).normalized();
    F.col(0) = t;
    F.col(1) = a.cross(t);
    F.col(2) = a;
    return F;
  }
  const Vec3 up = std::abs(a.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 u = a.cross(up).normalized();
  F.col(0) = a;
  F.col(1) = u;
  F.col(2) = a.cross(u);
  return F;
}

}  // namespace

extern "C" {

d2f_status d2f_pull_check(const d2f_pull* p, d2f_error* why) {
  if (p == nullptr) return cart_reason(why, D2F_ERR_NULL, "%s", "the pull is NULL");
  if (p->kind != D2F_JOINT_REVOLUTE && p->kind != D2F_JOINT_PRISMATIC)
    return cart_reason(why, D2F_ERR_INVALID, "pull kind %d is neither revolute (1) nor prismatic (2)", p->kind);
  if (!all_finite(p->axis, 3) || !all_finite(p->origin, 3) || !all_finite(p->grasp, 16) || !std::isfinite(p->q_start) ||
      !std::isfinite(p->q_goal) || !std::isfinite(p->lead))
    return cart_reason(why, D2F_ERR_INVALID, "%s", "the pull's axis, origin, grasp, openings and lead must be finite");
  const double an = Eigen::Map<const Vec3>(p->axis).norm();
  if (std::abs(an - 1.0) > 1e-6) return cart_reason(why, D2F_ERR_INVALID, "the pull's axis has length %g, not 1", an);
  if (Eigen::Map<const Vec3>(p->origin).norm() > D2F_MAX_POSITION)
    return cart_reason(why, D2F_ERR_INVALID, "%s", "the pull's origin is beyond 1e6 m");
  const Eigen::Map<const Mat4R> G(p->grasp);
  const Mat3 R = G.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 || !(R.determinant() > 0.0) ||
      G.row(3).cwiseAbs().head<3>().maxCoeff() != 0.0 || G(3, 3) != 1.0 || G.col(3).head<3>().norm() > D2F_MAX_POSITION)
    return cart_reason(why, D2F_ERR_INVALID, "%s", "the pull's grasp is not a rigid transform (rotation, translation, last row 0 0 0 1)");
  const bool rev = p->kind == D2F_JOINT_REVOLUTE;
  const double travel = std::abs(p->q_goal - p->q_start), max_travel = rev ? D2F_MAX_PULL_TRAVEL_RAD : D2F_MAX_PULL_TRAVEL_M;
  if (travel > max_travel || std::abs(p->q_start) > D2F_MAX_POSITION)
    return cart_reason(why, D2F_ERR_INVALID, "the pull's travel %g %s is beyond %g", travel, rev ? "rad" : "m", max_travel);
  const double max_lead = rev ? D2F_MAX_PULL_LEAD_RAD : D2F_MAX_PULL_LEAD_M;
  if (!(p->lead > 0.0) || p->lead > max_lead)
    return cart_reason(why, D2F_ERR_INVALID, "the pull's lead %g %s is outside (0, %g]", p->lead, rev ? "rad" : "m", max_lead);
  d2f_cartesian_impedance g = p->gains;
  const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::memcpy(g.frame, eye, sizeof eye);
  d2f_error inner{};
  const d2f_status s = d2f_cartesian_impedance_check(&g, &inner);
  if (s != D2F_OK) return cart_reason(why, s, "the pull's gains: %.200s", inner.message);
  return D2F_OK;
}

d2f_status d2f_pull_reference(const d2f_pull* p, double opening, double* pose_out, double* frame_out) {
  if (p == nullptr || pose_out == nullptr) return D2F_ERR_NULL;
  const d2f_status valid = d2f_pull_check(p, nullptr);
  if (valid != D2F_OK) return valid;
  if (!std::isfinite(opening)) return D2F_ERR_NOT_FINITE;
  const double lo = std::min(p->q_start, p->q_goal), hi = std::max(p->q_start, p->q_goal);
  const double q = std::clamp(opening, lo, hi);
  Mat3 R;
  Vec3 t;
  joint_motion(*p, q - p->q_start, R, t);
  const Eigen::Map<const Mat4R> G(p->grasp);
  Mat4R T = Mat4R::Identity();
  T.topLeftCorner<3, 3>() = R * G.topLeftCorner<3, 3>();
  T.topRightCorner<3, 1>() = R * G.topRightCorner<3, 1>() + t;
  if (!T.allFinite()) return D2F_ERR_NOT_FINITE;
  Eigen::Map<Mat4R> pose(pose_out);
  pose = T;
  if (frame_out != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> frame(frame_out);
    frame = motion_frame(*p, T.topRightCorner<3, 1>());
  }
  return q == opening ? D2F_OK : D2F_CLAMPED;
}

d2f_status d2f_pull_opening(const d2f_pull* p, const double* tcp_position, double* opening_out) {
  if (p == nullptr || tcp_position == nullptr || opening_out == nullptr) return D2F_ERR_NULL;
  const d2f_status valid = d2f_pull_check(p, nullptr);
  if (valid != D2F_OK) return valid;
  if (!all_finite(tcp_position, 3)) return D2F_ERR_NOT_FINITE;
  const Vec3 a = Eigen::Map<const Vec3>(p->axis).normalized();
  const Vec3 x0(p->grasp[3], p->grasp[7], p->grasp[11]), x = Eigen::Map<const Vec3>(tcp_position);
  double progress;
  if (p->kind == D2F_JOINT_PRISMATIC) {
    progress = (x - x0).dot(a);
  } else {
    const Vec3 o = Eigen::Map<const Vec3>(p->origin);
    Vec3 r0 = x0 - o, r = x - o;
    r0 -= r0.dot(a) * a;
    r -= r.dot(a) * a;
    progress = std::atan2(r0.cross(r).dot(a), r0.dot(r));
  }
  *opening_out = p->q_start + progress;
  return D2F_OK;
}

d2f_trajectory* d2f_trajectory_with_pull(const d2f_trajectory* traj, const d2f_pull* pull, d2f_error* err) {
  if (traj == nullptr || pull == nullptr) {
    set_error(err, D2F_ERR_NULL, "trajectory and pull must not be NULL");
    return nullptr;
  }
  d2f_error why{};
  if (d2f_pull_check(pull, &why) != D2F_OK) {
    set_error(err, why.status, why.message);
    return nullptr;
  }
  if (pull->gains.dof != static_cast<std::size_t>(traj->spline.dof())) {
    set_error(err, D2F_ERR_SIZE, "the pull's gains are for " + std::to_string(pull->gains.dof) + " joints, the trajectory has " +
                                     std::to_string(traj->spline.dof()));
    return nullptr;
  }
  auto* t = new (std::nothrow) d2f_trajectory;
  if (t == nullptr) {
    set_error(err, D2F_ERR_INVALID, "out of memory");
    return nullptr;
  }
  try {
    *t = *traj;
  } catch (...) {
    delete t;
    set_error(err, D2F_ERR_INVALID, "out of memory");
    return nullptr;
  }
  t->has_pull = true;
  t->pull = *pull;
  set_error(err, D2F_OK, "");
  return t;
}

int d2f_trajectory_has_pull(const d2f_trajectory* traj) { return traj != nullptr && traj->has_pull ? 1 : 0; }

d2f_status d2f_trajectory_pull(const d2f_trajectory* traj, d2f_pull* out) {
  if (traj == nullptr || out == nullptr) return D2F_ERR_NULL;
  if (!traj->has_pull) return D2F_ERR_INVALID;
  *out = traj->pull;
  return D2F_OK;
}

}  // extern "C"

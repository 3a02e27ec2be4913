// The C face for controllers: sampling = the planner's spline, files (round trip, corrupt, truncated),
// safety statuses, impedance, watchdog, plan hand-over, and an allocation-free tick.
#include <d2f/control.h>
#include <d2f/spline/joint_trajectory.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "no_malloc.hpp"

namespace {

struct Fixture {
  static constexpr int kK = 6, kN = 7;
  std::vector<double> times, positions, lower, upper;
  Fixture() {
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double t = 0.0;
    for (int k = 0; k < kK; ++k) {
      times.push_back(t);
      t += 0.3 + 0.2 * (u(rng) + 1.0);
      for (int j = 0; j < kN; ++j) positions.push_back(u(rng));
    }
    lower.assign(kN, -2.0);
    upper.assign(kN, 2.0);
  }
  d2f_trajectory* make(d2f_error* err = nullptr) const {
    return d2f_trajectory_from_arrays(kK, kN, times.data(), positions.data(), lower.data(), upper.data(), err);
  }
};

std::string temp_path(const char* name) { return std::string(::testing::TempDir()) + name; }

std::vector<char> read_file(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void write_file(const std::string& p, const std::vector<char>& b) {
  std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}

TEST(Control, SamplesThePlannersSpline) {
  const Fixture f;
  d2f_trajectory* traj = f.make();
  ASSERT_NE(traj, nullptr);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const d2f::spline::JointTrajectory ref(Eigen::Map<const Eigen::VectorXd>(f.times.data(), Fixture::kK),
                                         Eigen::Map<const RowMajor>(f.positions.data(), Fixture::kK, Fixture::kN));
  EXPECT_EQ(d2f_trajectory_duration(traj), ref.duration());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, ref.duration() + 0.5);
  for (int i = 0; i < 1000; ++i) {
    const double t = u(rng);
    double q[7], qd[7], qdd[7], rq[7], rqd[7], rqdd[7];
    ASSERT_GE(d2f_trajectory_sample(traj, t, q, qd, qdd), 0);
    ref.sample(t, rq, rqd, rqdd);
    for (int j = 0; j < 7; ++j) {
      EXPECT_EQ(q[j], rq[j]);
      EXPECT_EQ(qd[j], rqd[j]);
      EXPECT_EQ(qdd[j], rqdd[j]);
    }
  }
  d2f_trajectory_free(traj);
}

TEST(Control, ClampsToLimitsAndHoldsTheEnds) {
  Fixture f;
  f.upper.assign(Fixture::kN, 0.1);
  f.lower.assign(Fixture::kN, -0.1);
  d2f_trajectory* traj = f.make();
  ASSERT_NE(traj, nullptr);
  double q[7], qd[7];
  int clamped = 0;
  for (double t = 0.0; t < d2f_trajectory_duration(traj); t += 0.01) {
    const d2f_status s = d2f_trajectory_sample(traj, t, q, qd, nullptr);
    ASSERT_GE(s, 0);
    clamped += s == D2F_CLAMPED;
    for (double v : q) EXPECT_LE(std::abs(v), 0.1);
  }
  EXPECT_GT(clamped, 0);
  d2f_trajectory_free(traj);
  const Fixture g;
  traj = g.make();
  d2f_trajectory_sample(traj, -3.0, q, qd, nullptr);
  for (int j = 0; j < 7; ++j) EXPECT_EQ(q[j], g.positions[j]);
  d2f_trajectory_sample(traj, 1e6, q, qd, nullptr);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(q[j], g.positions[(Fixture::kK - 1) * 7 + j]);
    EXPECT_EQ(qd[j], 0.0);
  }
  d2f_trajectory_free(traj);
}

TEST(Control, FileRoundTripIsExact) {
  const Fixture f;
  d2f_trajectory* traj = f.make();
  const std::string p = temp_path("roundtrip.d2ftraj");
  d2f_error err;
  ASSERT_EQ(d2f_trajectory_save(traj, p.c_str(), &err), D2F_OK) << err.message;
  d2f_trajectory* back = d2f_trajectory_load(p.c_str(), &err);
  ASSERT_NE(back, nullptr) << err.message;
  for (double t = -0.1; t < 4.0; t += 0.0137) {
    double a[7], b[7];
    d2f_trajectory_sample(traj, t, a, nullptr, nullptr);
    d2f_trajectory_sample(back, t, b, nullptr, nullptr);
    for (int j = 0; j < 7; ++j) EXPECT_EQ(a[j], b[j]);
  }
  d2f_trajectory_free(traj);
  d2f_trajectory_free(back);
}

TEST(Control, CorruptOrTruncatedFilesAreRejectedWithAMessage) {
  const Fixture f;
  d2f_trajectory* traj = f.make();
  const std::string p = temp_path("good.d2ftraj"), q = temp_path("bad.d2ftraj");
  ASSERT_EQ(d2f_trajectory_save(traj, p.c_str(), nullptr), D2F_OK);
  d2f_trajectory_free(traj);
  const std::vector<char> good = read_file(p);
  d2f_error err;
  auto expect_rejected = [&](const std::vector<char>& bytes, const char* needle) {
    write_file(q, bytes);
    EXPECT_EQ(d2f_trajectory_load(q.c_str(), &err), nullptr);
    EXPECT_EQ(err.status, D2F_ERR_FORMAT);
    EXPECT_NE(std::string(err.message).find(needle), std::string::npos) << err.message;
  };
  std::vector<char> b = good;
  b[100] ^= 0x10;
  expect_rejected(b, "CRC-32 mismatch");
  expect_rejected(std::vector<char>(good.begin(), good.end() - 9), "truncated");
  expect_rejected(std::vector<char>(good.begin(), good.begin() + 10), "too short");
  b = good;
  b[0] = 'X';
  expect_rejected(b, "bad magic");
  b = good;
  b[8] = 7;
  expect_rejected(b, "version 7");
  EXPECT_EQ(d2f_trajectory_load("/nonexistent/x.d2ftraj", &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_FILE);
  EXPECT_EQ(d2f_trajectory_load(nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_NULL);
}

TEST(Control, BadInputsAreStatuses) {
  const Fixture f;
  d2f_trajectory* traj = f.make();
  double q[7];
  EXPECT_EQ(d2f_trajectory_sample(nullptr, 0.0, q, nullptr, nullptr), D2F_ERR_NULL);
  EXPECT_EQ(d2f_trajectory_sample(traj, std::nan(""), q, nullptr, nullptr), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_trajectory_sample(traj, INFINITY, q, nullptr, nullptr), D2F_ERR_NOT_FINITE);
  EXPECT_TRUE(std::isnan(d2f_trajectory_duration(nullptr)));
  EXPECT_EQ(d2f_trajectory_dof(nullptr), 0u);
  d2f_trajectory_free(nullptr);
  d2f_trajectory_free(traj);

  d2f_error err;
  std::vector<double> t = f.times;
  t[3] = t[2];
  EXPECT_EQ(d2f_trajectory_from_arrays(6, 7, t.data(), f.positions.data(), nullptr, nullptr, &err), nullptr);
  EXPECT_NE(std::string(err.message).find("increase strictly"), std::string::npos) << err.message;
  std::vector<double> p = f.positions;
  p[5] = std::nan("");
  EXPECT_EQ(d2f_trajectory_from_arrays(6, 7, f.times.data(), p.data(), nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_trajectory_from_arrays(0, 7, f.times.data(), f.positions.data(), nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_SIZE);
  EXPECT_EQ(d2f_trajectory_from_arrays(1, 17, f.times.data(), f.positions.data(), nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_SIZE);
  std::vector<double> lo = f.upper, hi = f.lower;  // swapped
  EXPECT_EQ(d2f_trajectory_from_arrays(6, 7, f.times.data(), f.positions.data(), lo.data(), hi.data(), &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  EXPECT_STREQ(d2f_status_name(D2F_ERR_STALE), "D2F_ERR_STALE");
}

// Issue 14: finite but degenerate inputs made d2f_trajectory_sample return D2F_OK with NaN.
TEST(Control, DegenerateInputsAreRefusedAtConstruction) {
  d2f_error err;
  const double pos[2] = {0.0, 1.0};
  const double tiny_step[2] = {0.0, 1e-300};
  EXPECT_EQ(d2f_trajectory_from_arrays(2, 1, tiny_step, pos, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  EXPECT_NE(std::string(err.message).find("below the minimum"), std::string::npos) << err.message;
  const double times[2] = {0.0, 1.0};
  const double huge[2] = {0.0, 1e308};
  EXPECT_EQ(d2f_trajectory_from_arrays(2, 1, times, huge, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  EXPECT_NE(std::string(err.message).find("beyond the bound"), std::string::npos) << err.message;
  const double late[2] = {0.0, 1e300};
  EXPECT_EQ(d2f_trajectory_from_arrays(2, 1, late, pos, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  const double lo[1] = {-1e300}, hi[1] = {INFINITY};
  EXPECT_EQ(d2f_trajectory_from_arrays(2, 1, times, pos, lo, hi, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  const double lo_inf[1] = {INFINITY};
  EXPECT_EQ(d2f_trajectory_from_arrays(2, 1, times, pos, lo_inf, hi, &err), nullptr);
  // Timing: a waypoint of 1e308, limits that are inf, NaN or so small the motion never ends.
  const double v[1] = {1.0}, a[1] = {1.0}, v_inf[1] = {INFINITY}, v_tiny[1] = {1e-300};
  EXPECT_EQ(d2f_trajectory_from_waypoints(2, 1, huge, v, a, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(d2f_trajectory_from_waypoints(2, 1, pos, v_inf, a, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_trajectory_from_waypoints(2, 1, pos, v_tiny, a, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  EXPECT_EQ(d2f_trajectory_from_waypoints(2, 1, pos, v, v_tiny, nullptr, nullptr, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_INVALID);
  // The C++ spline the planner (Python plan.JointTrajectory) uses refuses the same.
  EXPECT_THROW(d2f::spline::JointTrajectory(Eigen::Vector2d(0.0, 1e-300), Eigen::Vector2d(0.0, 1.0)), std::invalid_argument);
  EXPECT_THROW(d2f::spline::JointTrajectory(Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(0.0, 1e308)), std::invalid_argument);
}

// Random trajectories at the edges of what is accepted: every successful sample is finite.
TEST(Control, SampleIsNeverOkWithANonFiniteValue) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int built = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int k = 2 + trial % 6, n = 1 + trial % 7;
    std::vector<double> times(k), pos(k * n);
    double t = (trial % 2 ? -1.0 : 1.0) * D2F_MAX_TIME * 0.5 * std::abs(u(rng));
    for (int i = 0; i < k; ++i) {
      times[i] = t;
      t += (trial % 3 == 0) ? D2F_MIN_TIME_STEP * (1.0 + std::abs(u(rng))) : std::pow(10.0, 6 * u(rng));
    }
    for (double& p : pos) p = D2F_MAX_POSITION * u(rng);
    d2f_error err;
    d2f_trajectory* traj = d2f_trajectory_from_arrays(k, n, times.data(), pos.data(), nullptr, nullptr, &err);
    if (traj == nullptr) continue;
    ++built;
    for (int s = 0; s < 200; ++s) {
      const double ts = times[0] + (times[k - 1] - times[0]) * (0.5 + 0.6 * u(rng));
      double q[7], qd[7], qdd[7];
      if (d2f_trajectory_sample(traj, ts, q, qd, qdd) >= 0) {
        for (int j = 0; j < n; ++j) {
          ASSERT_TRUE(std::isfinite(q[j]) && std::isfinite(qd[j]) && std::isfinite(qdd[j])) << "trial " << trial;
        }
      }
    }
    d2f_trajectory_free(traj);
  }
  EXPECT_GT(built, 100);
}

TEST(Control, CheckStartRefusesAPlanAwayFromTheArm) {
  const Fixture f;
  d2f_trajectory* traj = f.make();
  ASSERT_NE(traj, nullptr);
  std::vector<double> q(f.positions.begin(), f.positions.begin() + Fixture::kN);
  double worst = -1.0;
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), 0.0, &worst), D2F_OK);
  EXPECT_EQ(worst, 0.0);
  q[3] += 1.6;  // the new user's 1.6 rad jump
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), 0.05, &worst), D2F_ERR_START);
  EXPECT_NEAR(worst, 1.6, 1e-12);
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), 2.0, nullptr), D2F_OK);
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), -1.0, nullptr), D2F_ERR_INVALID);
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), INFINITY, nullptr), D2F_ERR_INVALID);
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), std::nan(""), nullptr), D2F_ERR_INVALID);
  q[0] = std::nan("");
  EXPECT_EQ(d2f_trajectory_check_start(traj, q.data(), 0.05, nullptr), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_trajectory_check_start(nullptr, q.data(), 0.05, nullptr), D2F_ERR_NULL);
  EXPECT_EQ(d2f_trajectory_check_start(traj, nullptr, 0.05, nullptr), D2F_ERR_NULL);
  EXPECT_STREQ(d2f_status_name(D2F_ERR_START), "D2F_ERR_START");
  d2f_trajectory_free(traj);
}

TEST(Control, ClampsRefuseInfiniteOrNanLimits) {
  d2f_impedance g{1, {100.0}, {10.0}, {INFINITY}, {1.0}};
  const double zero[1] = {0.0}, far[1] = {1e9};
  double tau[1] = {42.0};
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, far, zero, tau), D2F_ERR_INVALID);  // was inf with D2F_OK
  EXPECT_EQ(tau[0], 42.0);
  g.torque_limit[0] = std::nan("");
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, far, zero, tau), D2F_ERR_INVALID);
  g.torque_limit[0] = 10.0;
  g.velocity_limit[0] = INFINITY;
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, far, zero, tau), D2F_ERR_INVALID);
  // Finite inputs whose error overflows: 0 · inf is NaN, never a torque.
  g.velocity_limit[0] = 1.0;
  g.stiffness[0] = 0.0;
  const double plus[1] = {1.7e308}, minus[1] = {-1.7e308};
  EXPECT_EQ(d2f_impedance_torque(&g, minus, zero, plus, zero, tau), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(tau[0], 42.0);
  g.stiffness[0] = 100.0;
  EXPECT_EQ(d2f_impedance_torque(&g, minus, zero, plus, zero, tau), D2F_CLAMPED);
  EXPECT_EQ(tau[0], 10.0);
}

TEST(Control, ImpedanceLawAndClamps) {
  d2f_impedance g{2, {100.0, 50.0}, {10.0, 5.0}, {10.0, 100.0}, {1.0, 1.0}};
  const double q[2] = {0.0, 0.1}, qd[2] = {0.0, 0.2}, qdes[2] = {0.01, 0.0}, qddes[2] = {0.5, 3.0};
  double tau[2];
  EXPECT_EQ(d2f_impedance_torque(&g, q, qd, qdes, qddes, tau), D2F_CLAMPED);  // qd_d[1] = 3 > 1
  EXPECT_DOUBLE_EQ(tau[0], 100.0 * 0.01 + 10.0 * 0.5);
  EXPECT_DOUBLE_EQ(tau[1], 50.0 * -0.1 + 5.0 * (1.0 - 0.2));
  const double far[2] = {1.0, 0.0}, zero[2] = {0.0, 0.0};
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, far, zero, tau), D2F_CLAMPED);
  EXPECT_DOUBLE_EQ(tau[0], 10.0);  // 100 N·m clamped to 10
  const double nan_state[2] = {std::nan(""), 0.0};
  tau[0] = 42.0;
  EXPECT_EQ(d2f_impedance_torque(&g, nan_state, zero, zero, zero, tau), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(tau[0], 42.0);  // untouched on error
  EXPECT_EQ(d2f_impedance_torque(nullptr, zero, zero, zero, zero, tau), D2F_ERR_NULL);
  g.torque_limit[1] = 0.0;
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, zero, zero, tau), D2F_ERR_INVALID);
  g.dof = 0;
  EXPECT_EQ(d2f_impedance_torque(&g, zero, zero, zero, zero, tau), D2F_ERR_SIZE);
}

// ---- the Cartesian impedance law

d2f_cartesian_impedance cartesian_gains(std::size_t dof) {
  d2f_cartesian_impedance g{};
  g.dof = dof;
  const double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::memcpy(g.frame, R, sizeof(R));
  const double k[6] = {1000, 100, 100, 20, 20, 20}, d[6] = {60, 20, 20, 1, 1, 1};
  std::memcpy(g.stiffness, k, sizeof(k));
  std::memcpy(g.damping, d, sizeof(d));
  g.force_limit = 30.0;
  g.moment_limit = 5.0;
  g.nullspace_stiffness = 10.0;
  g.nullspace_damping = 1.0;
  for (std::size_t j = 0; j < dof; ++j) g.torque_limit[j] = 80.0;
  return g;
}

TEST(Control, CartesianLawIsJacobianTransposeOfTheTaskFrameWrench) {
  // a task frame turned 90 deg about z: its first (stiff) axis is the base y
  d2f_cartesian_impedance g = cartesian_gains(6);
  g.nullspace_stiffness = g.nullspace_damping = 0.0;
  const double R[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  std::memcpy(g.frame, R, sizeof(R));
  double J[36] = {0};
  for (int i = 0; i < 6; ++i) J[i * 6 + i] = 1.0;  // identity: tau is the wrench
  const double e[6] = {0.01, 0.01, 0, 0, 0, 0.1}, de[6] = {0}, z[6] = {0};
  double tau[6];
  ASSERT_EQ(d2f_cartesian_impedance_torque(&g, J, e, de, z, z, z, tau), D2F_OK);
  EXPECT_NEAR(tau[0], 100 * 0.01, 1e-12);   // base x is the task's second axis: soft
  EXPECT_NEAR(tau[1], 1000 * 0.01, 1e-12);  // base y the first: stiff
  EXPECT_NEAR(tau[5], 20 * 0.1, 1e-12);
}

TEST(Control, CartesianLawClampsTheForceAndKeepsThePostureOutOfTheTask) {
  d2f_cartesian_impedance g = cartesian_gains(7);
  double J[42];
  for (int i = 0; i < 42; ++i) J[i] = std::cos(0.7 * i + 0.3);
  const double e[6] = {0.2, 0, 0, 0, 0, 0}, de[6] = {0}, q[7] = {0}, qd[7] = {0};
  const double qn[7] = {0.5, -0.3, 0.2, 0.1, -0.4, 0.3, 0.2};
  double tau[7];
  ASSERT_EQ(d2f_cartesian_impedance_torque(&g, J, e, de, q, qd, qn, tau), D2F_CLAMPED);  // 200 N > 30 N
  // tau = Jᵀ f (|f| = 30 N along x) + a null-space part that J maps to no task velocity: J·(tau − Jᵀ f) ≈ 0
  double r[6] = {0};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 7; ++j) r[i] += J[i * 7 + j] * (tau[j] - J[0 * 7 + j] * 30.0);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(r[i], 0.0, 1e-4) << i;
}

TEST(Control, CartesianGainsOutOfRangeAreRefusedWithAReason) {
  d2f_cartesian_impedance g = cartesian_gains(7);
  d2f_error why{};
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_OK);
  g.stiffness[0] = 1e5;
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("stiffness[0]"), std::string::npos) << why.message;
  g = cartesian_gains(7);
  g.force_limit = 0.0;
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("force_limit"), std::string::npos) << why.message;
  g = cartesian_gains(7);
  g.frame[0] = 2.0;  // not a rotation
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_ERR_INVALID);
  g = cartesian_gains(7);
  const double R[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};  // a reflection
  std::memcpy(g.frame, R, sizeof(R));
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_ERR_INVALID);
  g = cartesian_gains(0);
  EXPECT_EQ(d2f_cartesian_impedance_check(&g, &why), D2F_ERR_SIZE);
  // the torque call refuses the same, and NaN inputs, leaving the output untouched
  g = cartesian_gains(7);
  double J[42] = {0}, e[6] = {0}, de[6] = {0}, q[7] = {0}, tau[7] = {7, 7, 7, 7, 7, 7, 7};
  e[2] = std::nan("");
  EXPECT_EQ(d2f_cartesian_impedance_torque(&g, J, e, de, q, q, q, tau), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_cartesian_impedance_torque(&g, nullptr, e, de, q, q, q, tau), D2F_ERR_NULL);
  EXPECT_EQ(tau[0], 7.0);
}

// A door on a vertical hinge through (0.5, 0.2, 0): the hand holds its handle 0.3 m from the hinge,
// fingers pointing down, and pulls it from 0 to 1.2 rad.
d2f_pull door_pull(int dof = 7) {
  d2f_pull p{};
  p.kind = D2F_JOINT_REVOLUTE;
  const double axis[3] = {0, 0, 1}, origin[3] = {0.5, 0.2, 0.0};
  const double grasp[16] = {1, 0, 0, 0.5, 0, -1, 0, -0.1, 0, 0, -1, 0.25, 0, 0, 0, 1};
  std::memcpy(p.axis, axis, sizeof axis);
  std::memcpy(p.origin, origin, sizeof origin);
  std::memcpy(p.grasp, grasp, sizeof grasp);
  p.q_start = 0.0;
  p.q_goal = 1.2;
  p.lead = 0.12;
  p.gains = cartesian_gains(dof);
  return p;
}

TEST(Control, PullReferenceTurnsTheGraspAboutTheHingeAndItsFrameFollowsTheArc) {
  const d2f_pull p = door_pull();
  double T[16], F[9];
  ASSERT_EQ(d2f_pull_reference(&p, 0.5, T, F), D2F_OK);
  // the handle (0.5, -0.1) turned 0.5 rad about (0.5, 0.2): radius 0.3, at angle -pi/2 + 0.5
  const double a = -M_PI / 2 + 0.5;
  EXPECT_NEAR(T[3], 0.5 + 0.3 * std::cos(a), 1e-12);
  EXPECT_NEAR(T[7], 0.2 + 0.3 * std::sin(a), 1e-12);
  EXPECT_NEAR(T[11], 0.25, 1e-12);
  EXPECT_NEAR(T[0], std::cos(0.5), 1e-12);  // the hand turned with the door
  EXPECT_NEAR(T[4], std::sin(0.5), 1e-12);
  // frame columns: the arc's tangent (the direction of opening), across it, the axis
  EXPECT_NEAR(F[0], -std::sin(a), 1e-12);
  EXPECT_NEAR(F[3], std::cos(a), 1e-12);
  EXPECT_NEAR(F[8], 1.0, 1e-12);
  // the measured opening of that pose is the opening it was made for
  const double x[3] = {T[3], T[7], T[11]};
  double q = 0.0;
  ASSERT_EQ(d2f_pull_opening(&p, x, &q), D2F_OK);
  EXPECT_NEAR(q, 0.5, 1e-12);
  // past the goal: the goal's pose, D2F_CLAMPED
  double G[16];
  ASSERT_EQ(d2f_pull_reference(&p, 1.2, G, nullptr), D2F_OK);
  EXPECT_EQ(d2f_pull_reference(&p, 2.0, T, nullptr), D2F_CLAMPED);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(T[i], G[i], 1e-12) << i;
  // a drawer: the grasp slides along the axis, the frame's first column is the axis
  d2f_pull d = door_pull();
  d.kind = D2F_JOINT_PRISMATIC;
  const double ax[3] = {-1, 0, 0};
  std::memcpy(d.axis, ax, sizeof ax);
  d.q_goal = 0.2;
  d.lead = 0.025;
  ASSERT_EQ(d2f_pull_reference(&d, 0.15, T, F), D2F_OK);
  EXPECT_NEAR(T[3], 0.35, 1e-12);
  EXPECT_NEAR(F[0], -1.0, 1e-12);
}

TEST(Control, APullOutOfRangeIsRefusedWithAReason) {
  d2f_error why{};
  d2f_pull p = door_pull();
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_OK);
  p.gains.stiffness[1] = 9000.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("stiffness[1]"), std::string::npos) << why.message;
  p = door_pull();
  p.gains.force_limit = 500.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("force_limit"), std::string::npos) << why.message;
  p = door_pull();
  p.axis[2] = 2.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("axis"), std::string::npos) << why.message;
  p = door_pull();
  p.grasp[15] = 2.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  p = door_pull();
  p.lead = 0.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  EXPECT_NE(std::string(why.message).find("lead"), std::string::npos) << why.message;
  p = door_pull();
  p.q_goal = 10.0;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  p = door_pull();
  p.kind = 3;
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  p = door_pull();
  p.origin[0] = std::nan("");
  EXPECT_EQ(d2f_pull_check(&p, &why), D2F_ERR_INVALID);
  // the reference refuses the same and leaves its output untouched
  double T[16] = {7};
  EXPECT_EQ(d2f_pull_reference(&p, 0.1, T, nullptr), D2F_ERR_INVALID);
  EXPECT_EQ(T[0], 7.0);
  // a trajectory takes only a pull for as many joints as it has
  const Fixture f;
  d2f_trajectory* traj = f.make();
  d2f_error err{};
  const d2f_pull six = door_pull(6);
  EXPECT_EQ(d2f_trajectory_with_pull(traj, &six, &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_SIZE);
  d2f_trajectory_free(traj);
}

TEST(Control, APullTravelsInVersion2OfTheFileAndABadOneIsRefusedOnLoad) {
  const Fixture f;
  d2f_trajectory* plain = f.make();
  const d2f_pull p = door_pull();
  d2f_error err{};
  d2f_trajectory* traj = d2f_trajectory_with_pull(plain, &p, &err);
  ASSERT_NE(traj, nullptr) << err.message;
  EXPECT_EQ(d2f_trajectory_has_pull(plain), 0);
  EXPECT_EQ(d2f_trajectory_has_pull(traj), 1);
  const std::string path = temp_path("pull.d2ftraj"), path1 = temp_path("plain.d2ftraj");
  ASSERT_EQ(d2f_trajectory_save(traj, path.c_str(), &err), D2F_OK) << err.message;
  ASSERT_EQ(d2f_trajectory_save(plain, path1.c_str(), &err), D2F_OK);
  std::vector<char> bytes = read_file(path), bytes1 = read_file(path1);
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  EXPECT_EQ(version, 2u);
  std::memcpy(&version, bytes1.data() + 8, 4);
  EXPECT_EQ(version, 1u);  // no pull: what earlier releases read
  EXPECT_EQ(bytes.size(), bytes1.size() + 4 + 8 * (3 + 3 + 16 + 3 + 6 + 6 + 4 + 7));
  d2f_trajectory* back = d2f_trajectory_load(path.c_str(), &err);
  ASSERT_NE(back, nullptr) << err.message;
  d2f_pull q{};
  ASSERT_EQ(d2f_trajectory_pull(back, &q), D2F_OK);
  EXPECT_EQ(q.kind, p.kind);
  EXPECT_EQ(std::memcmp(q.grasp, p.grasp, sizeof p.grasp), 0);
  EXPECT_EQ(q.lead, p.lead);
  EXPECT_EQ(q.gains.force_limit, p.gains.force_limit);
  EXPECT_EQ(std::memcmp(q.gains.torque_limit, p.gains.torque_limit, 7 * sizeof(double)), 0);
  EXPECT_EQ(d2f_trajectory_pull(plain, &q), D2F_ERR_INVALID);
  // a file whose force limit is out of range (its CRC made right again): refused, naming the field
  const std::size_t head = 8 + 4 + 4 + 8, doubles = 6 + 6 * 7 + 2 * 7;
  const std::size_t force_at = head + 8 * doubles + 4 + 8 * (3 + 3 + 16 + 3 + 6 + 6);
  const double bad = 1000.0;
  std::memcpy(bytes.data() + force_at, &bad, 8);
  const std::uint32_t crc = [&] {
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::size_t i = 0; i + 4 < bytes.size(); ++i) {
      c ^= static_cast<unsigned char>(bytes[i]);
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xFFFFFFFFu;
  }();
  std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
  write_file(path, bytes);
  EXPECT_EQ(d2f_trajectory_load(path.c_str(), &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_FORMAT);
  EXPECT_NE(std::string(err.message).find("force_limit"), std::string::npos) << err.message;
  // truncated inside the pull
  bytes.resize(bytes.size() - 20);
  write_file(path, bytes);
  EXPECT_EQ(d2f_trajectory_load(path.c_str(), &err), nullptr);
  EXPECT_EQ(err.status, D2F_ERR_FORMAT);
  d2f_trajectory_free(back);
  d2f_trajectory_free(traj);
  d2f_trajectory_free(plain);
}

TEST(Control, Watchdog) {
  d2f_watchdog w;
  EXPECT_EQ(d2f_watchdog_init(&w, 0.0), D2F_ERR_INVALID);
  ASSERT_EQ(d2f_watchdog_init(&w, 0.005), D2F_OK);
  EXPECT_EQ(d2f_watchdog_check(&w, 0.0), D2F_ERR_STALE);  // never fed
  d2f_watchdog_feed(&w, 1.0);
  EXPECT_EQ(d2f_watchdog_check(&w, 1.004), D2F_OK);
  EXPECT_EQ(d2f_watchdog_check(&w, 1.006), D2F_ERR_STALE);
  EXPECT_EQ(d2f_watchdog_check(&w, std::nan("")), D2F_ERR_NOT_FINITE);
  EXPECT_EQ(d2f_watchdog_feed(nullptr, 0.0), D2F_ERR_NULL);
}

TEST(Control, SlotHandsOverAndRetires) {
  const Fixture f;
  d2f_slot* s = d2f_slot_create();
  EXPECT_EQ(d2f_slot_update(s), 0);
  EXPECT_EQ(d2f_slot_active(s), nullptr);
  d2f_trajectory* a = f.make();
  d2f_trajectory* b = f.make();
  d2f_trajectory* c = f.make();
  ASSERT_EQ(d2f_slot_publish(s, a), D2F_OK);
  EXPECT_EQ(d2f_slot_update(s), 1);
  EXPECT_EQ(d2f_slot_active(s), a);
  d2f_slot_publish(s, b);
  EXPECT_EQ(d2f_slot_update(s), 1);  // a retired
  EXPECT_EQ(d2f_slot_active(s), b);
  d2f_slot_publish(s, c);  // also collects a
  EXPECT_EQ(d2f_slot_update(s), 1);
  EXPECT_EQ(d2f_slot_active(s), c);
  EXPECT_EQ(d2f_slot_update(s), 0);  // nothing new: stays on c
  EXPECT_EQ(d2f_slot_active(s), c);
  d2f_slot_publish(s, f.make());
  d2f_slot_publish(s, f.make());  // replaces the one not picked up yet (freed by the producer)
  EXPECT_EQ(d2f_slot_update(s), 1);
  d2f_slot_collect(s);
  d2f_slot_destroy(s);
  EXPECT_EQ(d2f_slot_publish(nullptr, nullptr), D2F_ERR_NULL);
}

TEST(Control, SlotUnderConcurrency) {
  // A planner thread publishes plans of increasing duration while the loop ticks: the loop only ever
  // sees newer plans, never a torn or freed one.
  d2f_slot* s = d2f_slot_create();
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int i = 1; i <= 2000; ++i) {
      const double times[2] = {0.0, double(i)};
      const double pos[2] = {0.0, 1.0};
      d2f_slot_publish(s, d2f_trajectory_from_arrays(2, 1, times, pos, nullptr, nullptr, nullptr));
    }
    done = true;
  });
  double last = 0.0;
  long ticks = 0;
  while (!done || ticks < 100000) {
    d2f_slot_update(s);
    if (const d2f_trajectory* t = d2f_slot_active(s)) {
      const double d = d2f_trajectory_duration(t);
      ASSERT_GE(d, last);
      last = d;
      double q;
      ASSERT_GE(d2f_trajectory_sample(t, 0.5 * d, &q, nullptr, nullptr), 0);
    }
    ++ticks;
  }
  producer.join();
  d2f_slot_collect(s);
  d2f_slot_update(s);
  EXPECT_EQ(d2f_trajectory_duration(d2f_slot_active(s)), 2000.0);
  d2f_slot_destroy(s);
}

// The Eigen allocation check is live in this (Release) build: a test of it that could not fail would
// prove nothing.
TEST(Control, TheEigenMallocCheckSeesAnAllocation) {
  d2f::test::NoEigenMalloc scope;
  Eigen::VectorXd v(64);
  v.setOnes();
  EXPECT_EQ(scope.count(), 1);
  EXPECT_EQ(v.sum(), 64.0);
}

TEST(Control, TheTickAllocatesNothing) {
  const Fixture f;
  d2f_slot* s = d2f_slot_create();
  d2f_slot_publish(s, f.make());
  d2f_impedance g{7, {}, {}, {}, {}};
  for (int j = 0; j < 7; ++j) {
    g.stiffness[j] = 300;
    g.damping[j] = 30;
    g.torque_limit[j] = 80;
    g.velocity_limit[j] = 2;
  }
  d2f_cartesian_impedance cg = cartesian_gains(7);
  const d2f_pull pull = door_pull();
  double x[3] = {0.45, -0.08, 0.25}, opening = 0.0, T_ref[16];
  double J[42], e[6] = {0.01, -0.02, 0.0, 0.05, 0.0, -0.02}, de[6] = {0}, tau_c[7];
  for (int i = 0; i < 42; ++i) J[i] = std::sin(0.37 * i);
  d2f_watchdog w;
  d2f_watchdog_init(&w, 0.01);
  double q[7] = {0}, qd[7] = {0}, q_d[7], qd_d[7], qdd_d[7], tau[7], sink = 0.0;
  const long before = g_allocations, mallocs_before = g_mallocs;
  d2f::test::NoEigenMalloc no_eigen_malloc;
  for (int k = 0; k < 100000; ++k) {
    const double t = k * 1e-3;
    d2f_slot_update(s);
    d2f_watchdog_feed(&w, t);
    if (d2f_watchdog_check(&w, t) != D2F_OK) break;
    d2f_trajectory_sample(d2f_slot_active(s), t, q_d, qd_d, qdd_d);
    d2f_impedance_torque(&g, q, qd, q_d, qd_d, tau);
    d2f_pull_opening(&pull, x, &opening);
    d2f_pull_reference(&pull, opening + pull.lead, T_ref, cg.frame);
    d2f_cartesian_impedance_torque(&cg, J, e, de, q, qd, q_d, tau_c);
    sink += tau[0] + tau_c[0] + T_ref[3];
    d2f_trajectory_sample(d2f_slot_active(s), std::nan(""), q_d, qd_d, qdd_d);  // error path too
    d2f_trajectory_check_start(d2f_slot_active(s), q, 0.1, nullptr);
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_EQ(g_mallocs - mallocs_before, 0);  // every malloc, in any library
  EXPECT_EQ(no_eigen_malloc.count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
  d2f_slot_destroy(s);
}

}  // namespace

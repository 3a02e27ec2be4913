// Median time per call of RobotModel's FK, FK+Jacobian and IK, in C++ (no Python in the loop).
// Usage: bench_kinematics [urdf] [configs.txt]
//   configs.txt: one configuration per line (7 numbers), so the Python bench can time Pinocchio on
//   exactly the same inputs; random in-limit configurations when absent.
// Output: one "name median_ns" line per measurement, then a human-readable table on stderr.
#include <d2f/kin/robot_model.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

template <typename F>
double median_ns_per_call(int repeats, int calls, F&& f) {
  std::vector<double> per_call;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i) f(i);
    const double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
    per_call.push_back(ns / calls);
  }
  std::nth_element(per_call.begin(), per_call.begin() + per_call.size() / 2, per_call.end());
  return per_call[per_call.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::string urdf = argc > 1 ? argv[1] : std::string(D2F_ROBOTS_DIR) + "/franka_panda/franka_panda.urdf";
  const d2f::kin::RobotModel m = d2f::kin::RobotModel::from_urdf_file(urdf, "panda_link0", "panda_grasptarget");
  std::vector<Eigen::VectorXd> qs;
  if (argc > 2) {
    std::ifstream in(argv[2]);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream is(line);
      Eigen::VectorXd q(m.dof());
      for (int i = 0; i < m.dof(); ++i) is >> q[i];
      if (is) qs.push_back(q);
    }
  }
  std::mt19937 rng(1);
  while (qs.size() < 1000) {
    Eigen::VectorXd q(m.dof());
    for (int i = 0; i < m.dof(); ++i) q[i] = std::uniform_real_distribution<double>(m.lower()[i], m.upper()[i])(rng);
    qs.push_back(q);
  }
  const int n = static_cast<int>(qs.size());

  // IK problems: the target of configuration k, seeded from k perturbed by N(0, 0.3 rad).
  std::vector<d2f::kin::Pose> targets(n);
  std::vector<Eigen::VectorXd> seeds(n);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (int k = 0; k < n; ++k) {
    targets[k] = m.fk(qs[k]);
    seeds[k] = qs[k];
    for (int i = 0; i < m.dof(); ++i) seeds[k][i] += noise(rng);
  }

  d2f::kin::Pose pose;
  d2f::kin::Jacobian jac(6, m.dof());
  volatile double sink = 0.0;
  const double fk = median_ns_per_call(15, n * 20, [&](int i) {
    pose = m.fk(qs[i % n]);
    sink = sink + pose(0, 3);
  });
  const double fkj = median_ns_per_call(15, n * 20, [&](int i) {
    m.fk_jacobian(qs[i % n], pose, jac);
    sink = sink + jac(0, 0);
  });
  int converged = 0;
  std::vector<double> ik_ns;
  for (int r = 0; r < 5; ++r) {
    for (int k = 0; k < n; ++k) {
      const auto t0 = Clock::now();
      const auto res = m.ik(targets[k], seeds[k]);
      ik_ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
      if (r == 0) converged += res.success();
    }
  }
  std::sort(ik_ns.begin(), ik_ns.end());
  const double ik = ik_ns[ik_ns.size() / 2];
  const double ik_p99 = ik_ns[static_cast<size_t>(0.99 * (ik_ns.size() - 1))];

  std::printf("fk_ns %.1f\nfk_jacobian_ns %.1f\nik_ns %.1f\nik_p99_ns %.1f\nik_success %d/%d\n", fk, fkj, ik, ik_p99,
              converged, n);
  std::fprintf(stderr, "d2f C++ (%d configurations): FK %.0f ns, FK+J %.0f ns, IK median %.1f us (p99 %.1f us), %d/%d\n",
               n, fk, fkj, ik / 1e3, ik_p99 / 1e3, converged, n);
  return 0;
}

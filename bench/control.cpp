// Controller tick benchmark (issue 8): 10⁶ ticks of slot update + watchdog + trajectory sample +
// joint impedance on a 7-joint plan; prints the median and p99.9 tick time and the machine's CPU.
#include <d2f/control.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

int main() {
  constexpr int kN = 7, kK = 40;
  std::vector<double> w(kK * kN);
  for (int k = 0; k < kK; ++k)
    for (int j = 0; j < kN; ++j) w[k * kN + j] = 0.5 * std::sin(0.3 * k + j);
  const double v[kN] = {1, 1, 1, 1, 1, 1, 1}, a[kN] = {5, 5, 5, 5, 5, 5, 5};
  d2f_trajectory* traj = d2f_trajectory_from_waypoints(kK, kN, w.data(), v, a, nullptr, nullptr, nullptr);
  d2f_slot* slot = d2f_slot_create();
  d2f_slot_publish(slot, traj);
  d2f_impedance g{kN, {600, 600, 600, 600, 250, 150, 50}, {50, 50, 50, 50, 30, 25, 15}, {87, 87, 87, 87, 12, 12, 12},
                  {2, 2, 2, 2, 2, 2, 2}};
  d2f_watchdog dog;
  d2f_watchdog_init(&dog, 0.005);
  const long n = 1000000;
  std::vector<double> ns(n);
  double q[kN] = {0}, qd[kN] = {0}, sink = 0.0;
  const double duration = d2f_trajectory_duration(traj);
  for (long k = 0; k < n; ++k) {
    const double t = (k % 100000) * 1e-3 * duration / 100.0;
    const auto t0 = std::chrono::steady_clock::now();
    d2f_slot_update(slot);
    d2f_watchdog_feed(&dog, t);
    double q_d[kN], qd_d[kN], qdd_d[kN], tau[kN];
    d2f_watchdog_check(&dog, t);
    d2f_trajectory_sample(d2f_slot_active(slot), t, q_d, qd_d, qdd_d);
    d2f_impedance_torque(&g, q, qd, q_d, qd_d, tau);
    const auto t1 = std::chrono::steady_clock::now();
    ns[k] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    sink += tau[0];
  }
  std::sort(ns.begin(), ns.end());
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  std::printf("# d2f control tick benchmark: %ld ticks, %d joints, %d-waypoint plan (sink %.3g)\n", n, kN, kK, sink);
  std::printf("# machine: %s\n", cpu.c_str());
  std::printf("tick median %.0f ns, p99 %.0f ns, p99.9 %.0f ns, max %.0f ns (target p99.9 <= 20 us)\n", ns[n / 2],
              ns[static_cast<size_t>(0.99 * (n - 1))], ns[static_cast<size_t>(0.999 * (n - 1))], ns[n - 1]);
  d2f_slot_destroy(slot);
  return 0;
}

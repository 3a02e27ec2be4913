// A 1 kHz joint-impedance loop following a d2f plan through the C controller API, on a simulated
// 7-joint plant (a double integrator per joint with the Panda's approximate link inertias; the
// Bullet world has no per-tick torque interface yet). Halfway through, a second plan is handed to
// the running loop through the lock-free slot, as a replanning thread would.
//
// Usage: example_controller_loop [plan.d2ftraj]   (default: a plan built here from waypoints)
#include <d2f/control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

int main(int argc, char** argv) {
  constexpr int kN = 7;
  const double lower[kN] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double upper[kN] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const double vmax[kN] = {1.0875, 1.0875, 1.0875, 1.0875, 1.305, 1.305, 1.305};  // half the datasheet
  const double amax[kN] = {7.5, 3.75, 5.0, 6.25, 7.5, 10.0, 10.0};
  d2f_error err;
  d2f_trajectory* first = nullptr;
  if (argc > 1) {
    first = d2f_trajectory_load(argv[1], &err);
  } else {
    const double waypoints[4 * kN] = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785,  //
                                      0.3, -0.5, 0.1, -2.0, 0.1, 1.6, 0.9,         //
                                      0.5, -0.3, 0.2, -1.8, 0.0, 1.7, 1.1,         //
                                      0.4, -0.4, 0.0, -2.1, -0.1, 1.8, 0.8};
    first = d2f_trajectory_from_waypoints(4, kN, waypoints, vmax, amax, lower, upper, &err);
  }
  if (first == nullptr) {
    std::fprintf(stderr, "cannot get a plan: %s (%s)\n", err.message, d2f_status_name(err.status));
    return 1;
  }
  const double duration = d2f_trajectory_duration(first);
  double q0[kN];
  d2f_trajectory_sample(first, 0.0, q0, nullptr, nullptr);

  d2f_slot* slot = d2f_slot_create();
  d2f_slot_publish(slot, first);
  d2f_impedance gains{kN, {600, 600, 600, 600, 250, 150, 50}, {50, 50, 50, 50, 30, 25, 15},
                      {87, 87, 87, 87, 12, 12, 12}, {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61}};
  const double inertia[kN] = {0.8, 0.8, 0.5, 0.5, 0.1, 0.1, 0.05};  // [kg·m²], rough
  d2f_watchdog dog;
  d2f_watchdog_init(&dog, 0.005);

  double q[kN], qd[kN] = {0};
  std::copy(q0, q0 + kN, q);
  const double dt = 1e-3;
  const long ticks = static_cast<long>((duration + 0.5) * 1000) * 2;
  double max_err = 0.0, sum_sq = 0.0, plan_start = 0.0;
  std::vector<double> tick_ns;
  tick_ns.reserve(ticks);
  bool replanned = false;
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    if (!replanned && t > duration + 0.5) {  // the "planner thread": go back to the start pose
      double here[kN];
      d2f_trajectory_sample(d2f_slot_active(slot), 1e9, here, nullptr, nullptr);
      double back[2 * kN];
      std::copy(here, here + kN, back);
      std::copy(q0, q0 + kN, back + kN);
      d2f_slot_publish(slot, d2f_trajectory_from_waypoints(2, kN, back, vmax, amax, lower, upper, nullptr));
      replanned = true;
    }
    const auto t0 = std::chrono::steady_clock::now();
    // --- the real-time tick: no allocation, no lock, no exception ---
    if (d2f_slot_update(slot)) plan_start = t;
    d2f_watchdog_feed(&dog, t);
    double q_d[kN], qd_d[kN], qdd_d[kN], tau[kN];
    if (d2f_watchdog_check(&dog, t) != D2F_OK ||
        d2f_trajectory_sample(d2f_slot_active(slot), t - plan_start, q_d, qd_d, qdd_d) < 0 ||
        d2f_impedance_torque(&gains, q, qd, q_d, qd_d, tau) < 0) {
      std::fprintf(stderr, "tick %ld: unsafe state, stopping\n", k);
      return 1;
    }
    // --- end of tick ---
    tick_ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
    for (int j = 0; j < kN; ++j) {  // plant: I q̈ = tau + I q̈_d (feed-forward), semi-implicit Euler
      qd[j] += (tau[j] / inertia[j] + qdd_d[j]) * dt;
      q[j] += qd[j] * dt;
      const double e = std::abs(q[j] - q_d[j]);
      max_err = std::max(max_err, e);
      sum_sq += e * e;
    }
  }
  std::sort(tick_ns.begin(), tick_ns.end());
  std::printf("followed a %.2f s plan and a replanned return at 1 kHz: %ld ticks\n", duration, ticks);
  std::printf("tracking error: max %.2e rad, rms %.2e rad; final error to start pose %.2e rad\n", max_err,
              std::sqrt(sum_sq / (ticks * kN)), std::abs(q[0] - q0[0]));
  std::printf("tick time: median %.0f ns, p99.9 %.0f ns\n", tick_ns[tick_ns.size() / 2],
              tick_ns[static_cast<size_t>(0.999 * (tick_ns.size() - 1))]);
  d2f_slot_collect(slot);
  d2f_slot_destroy(slot);
  return max_err < 0.05 ? 0 : 1;
}

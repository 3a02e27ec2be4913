// A 1 kHz control loop following a d2f plan through the C controller API (d2f/control.h), on the
// simulated Franka in Bullet (the bread scene, stepped at 1 ms). Each tick: pick up a newly handed-
// over plan (lock-free slot), feed the watchdog, sample the plan, compute the joint-impedance torque
// the real robot's controller would send, and command the simulated arm (Bullet's effort-limited
// joint motors track the same sample). Halfway, a replanning "thread" hands the loop a return plan.
//
// A plan must start where the arm is: one that starts farther than kStartTolerance from the arm's
// configuration is refused with its status (d2f_trajectory_check_start), never executed as a jump.
// The default run shows that refusal too, on a plan built 0.5 rad away.
//
// Usage: example_controller_loop [plan.d2ftraj]   (default: a plan built here from waypoints)
// Exit status: 0 success, 1 tracking failed or an unsafe tick, 2 the plan was refused.
#include <d2f/control.h>
#include <d2f/sim/world.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  constexpr int kN = 7;
  d2f::sim::Scene scene = d2f::sim::load_scene_file(std::string(D2F_SCENES_DIR) + "/bread_in_bowl.yaml");
  scene.physics.timestep = 1e-3;  // one physics step per controller tick
  d2f::sim::World world = d2f::sim::World::from_scene(scene, 0);

  const double lower[kN] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double upper[kN] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const double vmax[kN] = {1.0875, 1.0875, 1.0875, 1.0875, 1.305, 1.305, 1.305};  // half the datasheet
  const double amax[kN] = {7.5, 3.75, 5.0, 6.25, 7.5, 10.0, 10.0};
  const Eigen::VectorXd start = world.robot_q();
  d2f_error err;
  d2f_trajectory* first = nullptr;
  if (argc > 1) {
    first = d2f_trajectory_load(argv[1], &err);
  } else {
    std::vector<double> waypoints(start.data(), start.data() + kN);
    for (const auto& d : {std::vector<double>{0.3, 0.2, 0.1, 0.3, 0.1, -0.2, 0.2}, {0.5, 0.35, 0.2, 0.4, 0.0, -0.3, 0.4}}) {
      for (int j = 0; j < kN; ++j) waypoints.push_back(start[j] + d[j]);
    }
    first = d2f_trajectory_from_waypoints(3, kN, waypoints.data(), vmax, amax, lower, upper, &err);
  }
  if (first == nullptr) {
    std::fprintf(stderr, "cannot get a plan: %s (%s)\n", err.message, d2f_status_name(err.status));
    return 2;
  }
  // The plan must start at the arm (within kStartTolerance on every joint).
  constexpr double kStartTolerance = 0.05;  // [rad]
  auto refuses = [&](const d2f_trajectory* plan) {
    double worst = 0.0;
    const d2f_status s = d2f_trajectory_check_start(plan, start.data(), kStartTolerance, &worst);
    if (s != D2F_OK) {
      std::fprintf(stderr, "plan refused: %s, it starts %.3f rad from the arm (tolerance %.3f rad)\n", d2f_status_name(s),
                   worst, kStartTolerance);
    }
    return s != D2F_OK;
  };
  if (refuses(first)) {
    d2f_trajectory_free(first);
    return 2;
  }
  if (argc <= 1) {  // show the refusal: the same motion, starting 0.5 rad away on joint 4
    std::vector<double> away(start.data(), start.data() + kN);
    away[3] += 0.5;
    for (int j = 0; j < kN; ++j) away.push_back(start[j] + 0.1);
    d2f_trajectory* far = d2f_trajectory_from_waypoints(2, kN, away.data(), vmax, amax, lower, upper, &err);
    double worst = 0.0;
    const d2f_status s = far == nullptr ? err.status : d2f_trajectory_check_start(far, start.data(), kStartTolerance, &worst);
    d2f_trajectory_free(far);
    if (s != D2F_ERR_START) {
      std::fprintf(stderr, "a plan starting 0.5 rad away was not refused (%s)\n", d2f_status_name(s));
      return 1;
    }
    std::printf("refused a plan starting %.2f rad from the arm: %s\n", worst, d2f_status_name(s));
  }
  const double duration = d2f_trajectory_duration(first);
  d2f_slot* slot = d2f_slot_create();
  d2f_slot_publish(slot, first);
  const d2f_impedance gains{kN, {600, 600, 600, 600, 250, 150, 50}, {50, 50, 50, 50, 30, 25, 15},
                            {87, 87, 87, 87, 12, 12, 12}, {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61}};
  d2f_watchdog dog;
  d2f_watchdog_init(&dog, 0.005);

  const double dt = world.timestep();
  const long ticks = static_cast<long>(2 * (duration + 0.5) / dt);
  double max_err = 0.0, sum_sq = 0.0, plan_start = 0.0, max_tau = 0.0;
  std::vector<double> tick_ns;
  tick_ns.reserve(ticks);
  bool replanned = false;
  Eigen::VectorXd q_cmd(kN), qd_cmd(kN);
  for (long k = 0; k < ticks; ++k) {
    const double t = k * dt;
    if (!replanned && t > duration + 0.5) {  // the planner thread: back to the start pose
      double back[2 * kN];
      d2f_trajectory_sample(d2f_slot_active(slot), 1e9, back, nullptr, nullptr);
      std::copy(start.data(), start.data() + kN, back + kN);
      d2f_trajectory* ret = d2f_trajectory_from_waypoints(2, kN, back, vmax, amax, lower, upper, nullptr);
      const Eigen::VectorXd q_now = world.robot_q();
      if (ret == nullptr || d2f_trajectory_check_start(ret, q_now.data(), kStartTolerance, nullptr) != D2F_OK) {
        std::fprintf(stderr, "the return plan does not start at the arm: refused\n");
        d2f_trajectory_free(ret);
        return 2;
      }
      d2f_slot_publish(slot, ret);
      replanned = true;
    }
    const Eigen::VectorXd q = world.robot_q(), qd = world.robot_qd();
    const auto t0 = std::chrono::steady_clock::now();
    // --- the real-time tick: no allocation, no lock, no exception ---
    if (d2f_slot_update(slot)) plan_start = t;
    d2f_watchdog_feed(&dog, t);
    double q_d[kN], qd_d[kN], qdd_d[kN], tau[kN];
    if (d2f_watchdog_check(&dog, t) != D2F_OK ||
        d2f_trajectory_sample(d2f_slot_active(slot), t - plan_start, q_d, qd_d, qdd_d) < 0 ||
        d2f_impedance_torque(&gains, q.data(), qd.data(), q_d, qd_d, tau) < 0) {
      std::fprintf(stderr, "tick %ld: unsafe state, stopping\n", k);
      return 1;
    }
    // --- end of tick ---
    tick_ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
    for (int j = 0; j < kN; ++j) max_tau = std::max(max_tau, std::abs(tau[j]));
    q_cmd = Eigen::Map<const Eigen::VectorXd>(q_d, kN);
    qd_cmd = Eigen::Map<const Eigen::VectorXd>(qd_d, kN);
    world.set_robot_targets(q_cmd, qd_cmd);
    world.step(1);
    const Eigen::VectorXd e = world.robot_q() - q_cmd;
    max_err = std::max(max_err, e.cwiseAbs().maxCoeff());
    sum_sq += e.squaredNorm();
  }
  std::sort(tick_ns.begin(), tick_ns.end());
  const double final_err = (world.robot_q() - start).cwiseAbs().maxCoeff();
  std::printf("Bullet Franka followed a %.2f s plan and a replanned return at %.0f Hz: %ld ticks\n", duration, 1 / dt,
              ticks);
  std::printf("tracking error: max %.2e rad, rms %.2e rad; back at the start within %.2e rad\n", max_err,
              std::sqrt(sum_sq / (ticks * kN)), final_err);
  std::printf("impedance torque (logged, |tau| max %.1f N m); tick time: median %.0f ns, p99.9 %.0f ns\n", max_tau,
              tick_ns[tick_ns.size() / 2], tick_ns[static_cast<size_t>(0.999 * (tick_ns.size() - 1))]);
  d2f_slot_collect(slot);
  d2f_slot_destroy(slot);
  return max_err < 0.05 && final_err < 0.01 ? 0 : 1;
}

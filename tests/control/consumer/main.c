/* An out-of-tree C program against the installed d2f::control: build a plan, save and reload it,
 * follow it for one second of 1 kHz ticks on a double-integrator plant, and exercise the safety paths. */
#include <d2f/control.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(cond)                                                 \
  do {                                                              \
    if (!(cond)) {                                                  \
      fprintf(stderr, "consumer: check failed: %s (line %d)\n", #cond, __LINE__); \
      return 1;                                                     \
    }                                                               \
  } while (0)

int main(int argc, char** argv) {
  const char* path = argc > 1 ? argv[1] : "consumer_plan.d2ftraj";
  enum { K = 4, N = 2 };
  const double waypoints[K * N] = {0.0, 0.0, 0.3, -0.2, 0.5, 0.1, 0.4, 0.4};
  const double vmax[N] = {1.0, 1.0}, amax[N] = {4.0, 4.0}, lower[N] = {-1.0, -1.0}, upper[N] = {1.0, 1.0};
  d2f_error err;
  d2f_trajectory* built = d2f_trajectory_from_waypoints(K, N, waypoints, vmax, amax, lower, upper, &err);
  CHECK(built != NULL);
  CHECK(d2f_trajectory_save(built, path, &err) == D2F_OK);
  d2f_trajectory* traj = d2f_trajectory_load(path, &err);
  CHECK(traj != NULL);
  CHECK(d2f_trajectory_dof(traj) == N);
  CHECK(fabs(d2f_trajectory_duration(traj) - d2f_trajectory_duration(built)) == 0.0);

  /* A plan is refused when it starts away from the arm (the loop would execute a jump). */
  const double at_start[N] = {0.0, 0.0}, away[N] = {0.0, 1.6};
  double worst = 0.0;
  CHECK(d2f_trajectory_check_start(traj, at_start, 0.05, &worst) == D2F_OK && worst == 0.0);
  CHECK(d2f_trajectory_check_start(traj, away, 0.05, &worst) == D2F_ERR_START && fabs(worst - 1.6) < 1e-12);

  d2f_impedance gains = {N, {400.0, 400.0}, {40.0, 40.0}, {50.0, 50.0}, {2.0, 2.0}};
  d2f_watchdog dog;
  CHECK(d2f_watchdog_init(&dog, 0.01) == D2F_OK);
  double q[N] = {0.0, 0.0}, qd[N] = {0.0, 0.0}, max_err = 0.0;
  const double dt = 1e-3;
  const int ticks = (int)(d2f_trajectory_duration(traj) / dt) + 500;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    double q_d[N], qd_d[N], qdd_d[N], tau[N];
    CHECK(d2f_watchdog_feed(&dog, t) == D2F_OK);
    CHECK(d2f_watchdog_check(&dog, t) == D2F_OK);
    CHECK(d2f_trajectory_sample(traj, t, q_d, qd_d, qdd_d) >= 0);
    CHECK(d2f_impedance_torque(&gains, q, qd, q_d, qd_d, tau) >= 0);
    for (int j = 0; j < N; ++j) { /* unit-inertia double integrator, feed-forward acceleration */
      qd[j] += (tau[j] + qdd_d[j]) * dt;
      q[j] += qd[j] * dt;
      if (fabs(q[j] - q_d[j]) > max_err) max_err = fabs(q[j] - q_d[j]);
    }
  }
  CHECK(fabs(q[0] - 0.4) < 1e-3 && fabs(q[1] - 0.4) < 1e-3);
  CHECK(max_err < 0.05);

  /* Safety: bad inputs are statuses, never crashes. */
  double out[N];
  CHECK(d2f_trajectory_sample(NULL, 0.0, out, NULL, NULL) == D2F_ERR_NULL);
  CHECK(d2f_trajectory_sample(traj, NAN, out, NULL, NULL) == D2F_ERR_NOT_FINITE);
  double bad_q[N] = {NAN, 0.0};
  CHECK(d2f_impedance_torque(&gains, bad_q, qd, q, qd, out) == D2F_ERR_NOT_FINITE);
  CHECK(d2f_watchdog_check(&dog, 1e3) == D2F_ERR_STALE);
  CHECK(d2f_trajectory_load("/nonexistent/plan.d2ftraj", &err) == NULL && err.status == D2F_ERR_FILE);

  /* Hand a new plan to the loop. */
  d2f_slot* slot = d2f_slot_create();
  CHECK(slot != NULL);
  CHECK(d2f_slot_publish(slot, built) == D2F_OK);
  CHECK(d2f_slot_update(slot) == 1 && d2f_slot_active(slot) != NULL);
  d2f_slot_destroy(slot);
  d2f_trajectory_free(traj);
  remove(path);
  printf("consumer: ok, 1 kHz tracking error max %.2e rad over %d ticks\n", max_err, ticks);
  return 0;
}

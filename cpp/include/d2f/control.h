/* d2f/control.h — the embedded-controller face of d2f, usable from C and C++.
 *
 * Load a joint plan made by d2f (or build one from arrays), sample it every controller tick, turn the
 * sample into joint torques with a joint impedance law, and hand a new plan to a running loop — all
 * without allocating, locking or throwing in the tick. The sampler is the one d2f's planner, Python
 * face and simulator use (a C² cubic spline through the waypoints, at rest at both ends), so every
 * consumer follows the same motion.
 *
 * Conventions: SI units (s, rad, rad/s, N·m); arrays of `dof` doubles; positions row-major
 * (waypoint-major). Functions that can fail return a d2f_status (< 0 is an error, outputs are then
 * untouched) or NULL with a message in `err` (when `err` is not NULL).
 *
 * Real-time safety: d2f_trajectory_sample, d2f_trajectory_duration, d2f_trajectory_dof,
 * d2f_impedance_torque, d2f_cartesian_impedance_*, d2f_pull_check/reference/opening, d2f_trajectory_has_pull,
 * d2f_trajectory_pull, d2f_watchdog_*, d2f_slot_update and d2f_slot_active never allocate, lock
 * or throw. Loading, building, saving, freeing and d2f_slot_publish/collect do — call them outside the
 * tick.
 */
#ifndef D2F_CONTROL_H
#define D2F_CONTROL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Most joints a trajectory or an impedance law may have. */
#define D2F_MAX_DOF 16
/** Shortest time step between waypoints [s]. */
#define D2F_MIN_TIME_STEP 1e-6
/** Largest |time| of a waypoint [s]. */
#define D2F_MAX_TIME 1e7
/** Largest |position| of a waypoint or limit [rad or m]. */
#define D2F_MAX_POSITION 1e6

/** Outcome of a call. 0 is success, > 0 success with a remark, < 0 an error (outputs untouched). */
typedef enum d2f_status {
  D2F_OK = 0,
  D2F_CLAMPED = 1,         /**< success, but an output was clamped to a limit */
  D2F_ERR_NULL = -1,       /**< a required pointer was NULL */
  D2F_ERR_NOT_FINITE = -2, /**< an input was NaN or infinite */
  D2F_ERR_SIZE = -3,       /**< a size was zero, too large or inconsistent */
  D2F_ERR_FILE = -4,       /**< a file could not be opened, read or written */
  D2F_ERR_FORMAT = -5,     /**< a file is not a d2f trajectory, is truncated or corrupt */
  D2F_ERR_STALE = -6,      /**< the watchdog expired: no fresh command in time */
  D2F_ERR_INVALID = -7,    /**< any other invalid argument (times not increasing, bad limits, ...) */
  D2F_ERR_BUSY = -8,       /**< the slot's previous plan has not been collected yet */
  D2F_ERR_START = -9       /**< the plan starts farther than the tolerance from the arm's configuration */
} d2f_status;

/** A human-readable reason for a failed load/build/save. */
typedef struct d2f_error {
  d2f_status status;
  char message[256];
} d2f_error;

/** Short name of a status ("D2F_ERR_NOT_FINITE", ...). Never NULL. */
const char* d2f_status_name(d2f_status status);

/* ---- trajectories ------------------------------------------------------------------------------ */

/** An immutable timed joint trajectory with position limits. */
typedef struct d2f_trajectory d2f_trajectory;

/** Loads a trajectory file (format: see d2f_trajectory_save; versions 1 and 2). Rejects a missing,
 *  truncated or corrupt file, and a pull whose gains or geometry d2f_pull_check refuses, with a
 *  message. Returns NULL on failure. */
d2f_trajectory* d2f_trajectory_load(const char* path, d2f_error* err);

/** Builds a trajectory through `count` waypoints at the given `times` (strictly increasing) with
 *  position limits `lower`/`upper` (dof each; NULL for none). Refuses non-finite values, time steps
 *  below D2F_MIN_TIME_STEP, |times| above D2F_MAX_TIME, |positions| above D2F_MAX_POSITION, and a
 *  spline whose coefficients are not finite (checked once here, so sampling stays finite). Returns
 *  NULL on failure. */
d2f_trajectory* d2f_trajectory_from_arrays(size_t count, size_t dof, const double* times, const double* positions,
                                           const double* lower, const double* upper, d2f_error* err);

/** Builds a trajectory through `count` waypoints, timed rest to rest within the per-joint velocity
 *  and acceleration limits (the timing of d2f's planner). Returns NULL on failure. */
d2f_trajectory* d2f_trajectory_from_waypoints(size_t count, size_t dof, const double* positions,
                                              const double* velocity_limits, const double* acceleration_limits,
                                              const double* lower, const double* upper, d2f_error* err);

/** Writes `traj` to `path` atomically (temporary file, then rename). The file, little-endian:
 *  "D2FTRAJ\0", u32 version, u32 dof, u64 count, f64 times[count], f64 positions[count*dof],
 *  f64 lower[dof], f64 upper[dof], then (version 2 only: a trajectory carrying a d2f_pull) u32 kind,
 *  f64 axis[3], origin[3], grasp[16], q_start, q_goal, lead, stiffness[6], damping[6], force_limit,
 *  moment_limit, nullspace_stiffness, nullspace_damping, torque_limit[dof]; last a u32 CRC-32 (IEEE,
 *  zlib's) of all bytes before it. Version 1 (no pull) is what earlier releases wrote and read. */
d2f_status d2f_trajectory_save(const d2f_trajectory* traj, const char* path, d2f_error* err);

/** Samples position, velocity and acceleration at time t [s] into arrays of dof doubles (any output
 *  may be NULL). Before the start / after the end it holds the end point at rest. Positions are
 *  clamped to the limits (then D2F_CLAMPED). Never returns success with a non-finite output (then
 *  D2F_ERR_NOT_FINITE, outputs untouched). Errors: NULL trajectory, t not finite. */
d2f_status d2f_trajectory_sample(const d2f_trajectory* traj, double t, double* q_out, double* qd_out,
                                 double* qdd_out);

/** Checks that the plan starts where the arm is: D2F_OK when every joint of the plan's first sample
 *  (clamped to the limits, as d2f_trajectory_sample gives it) is within `tolerance` [rad] of `q`
 *  (dof doubles), D2F_ERR_START when one is farther — refuse such a plan, or it is executed as a
 *  jump. Errors: NULL pointers, non-finite q, tolerance negative or not finite (D2F_ERR_INVALID).
 *  If `worst` is not NULL it receives the largest |q_plan − q| [rad] (also on D2F_ERR_START).
 *  Allocation-free; call it when a plan is loaded or switched to. */
d2f_status d2f_trajectory_check_start(const d2f_trajectory* traj, const double* q, double tolerance, double* worst);

/** Duration [s] (NaN for a NULL trajectory). */
double d2f_trajectory_duration(const d2f_trajectory* traj);
/** Number of joints (0 for a NULL trajectory). */
size_t d2f_trajectory_dof(const d2f_trajectory* traj);
/** Frees a trajectory; NULL is ignored. */
void d2f_trajectory_free(d2f_trajectory* traj);

/* ---- joint impedance ---------------------------------------------------------------------------- */

/** Gains and clamps of tau = K (q_d − q) + D (qd_d − qd), per joint. */
typedef struct d2f_impedance {
  size_t dof;
  double stiffness[D2F_MAX_DOF];      /**< K [N·m/rad], ≥ 0 */
  double damping[D2F_MAX_DOF];        /**< D [N·m·s/rad], ≥ 0 */
  double torque_limit[D2F_MAX_DOF];   /**< |tau| ≤ this [N·m], finite and > 0 */
  double velocity_limit[D2F_MAX_DOF]; /**< |qd_d| is clamped to this [rad/s], finite and > 0 */
} d2f_impedance;

/** Computes tau (dof doubles) from the state (q, qd) and the command (q_d, qd_d). Returns D2F_CLAMPED
 *  when a velocity or torque clamp acted; errors for NULL pointers, NaN/inf inputs, bad gains
 *  (negative or non-finite gains, limits not finite and > 0: D2F_ERR_INVALID), and a torque that
 *  is not finite (D2F_ERR_NOT_FINITE); outputs are untouched on error. */
d2f_status d2f_impedance_torque(const d2f_impedance* gains, const double* q, const double* qd, const double* q_d,
                                const double* qd_d, double* tau_out);

/* ---- Cartesian impedance (pulling a door or a drawer compliantly) -------------------------------- */

/** Largest translational stiffness [N/m] and rotational stiffness [N·m/rad] of the Cartesian law
 *  (a Franka's own Cartesian impedance allows 3000 and 300). */
#define D2F_MAX_CART_STIFFNESS 5000.0
#define D2F_MAX_CART_ROT_STIFFNESS 500.0
/** Largest force limit [N] and moment limit [N·m] of the Cartesian law. */
#define D2F_MAX_CART_FORCE 200.0
#define D2F_MAX_CART_MOMENT 40.0

/** Gains and clamps of the Cartesian impedance law (Hogan's impedance control; the Jain & Kemp door
 *  opener's "stiff along the arc, soft across it"):
 *
 *    F   = R (K ∘ (Rᵀ e) + D ∘ (Rᵀ ė)),  F = [f; m], ‖f‖ ≤ force_limit, ‖m‖ ≤ moment_limit
 *    tau = Jᵀ F + (I − Jᵀ (J Jᵀ + λ I)⁻¹ J) (k_n (q_n − q) − d_n qd),  |tau_j| ≤ torque_limit[j]
 *
 *  e = [x_d − x; the rotation vector of R_d Rᵀ] and ė = [v_d − v; ω_d − ω], in the base frame; R =
 *  `frame` (its columns the task axes in the base frame), in which K and D are diagonal: e.g. its
 *  first axis along the door's arc (stiff), the other two across it (soft). q_n is a posture the
 *  redundant joints are drawn to inside the Jacobian's null space. Gravity is not in tau: a torque-
 *  controlled arm (a Franka's torque interface, d2f's Bullet arm) compensates it itself. */
typedef struct d2f_cartesian_impedance {
  size_t dof;
  double frame[9];            /**< R_base_task, row-major, a rotation (orthonormal within 1e-6, det +1) */
  double stiffness[6];        /**< [N/m ×3 in [0, D2F_MAX_CART_STIFFNESS], N·m/rad ×3 in [0, D2F_MAX_CART_ROT_STIFFNESS]] */
  double damping[6];          /**< [N·s/m ×3, N·m·s/rad ×3], finite, ≥ 0 */
  double force_limit;         /**< ‖f‖ ≤ this [N], in (0, D2F_MAX_CART_FORCE] */
  double moment_limit;        /**< ‖m‖ ≤ this [N·m], in (0, D2F_MAX_CART_MOMENT] */
  double nullspace_stiffness; /**< k_n [N·m/rad], finite, ≥ 0 */
  double nullspace_damping;   /**< d_n [N·m·s/rad], finite, ≥ 0 */
  double torque_limit[D2F_MAX_DOF]; /**< |tau_j| ≤ this [N·m], finite and > 0 */
} d2f_cartesian_impedance;

/** Checks the gains: D2F_OK, or D2F_ERR_SIZE (dof 0 or > D2F_MAX_DOF) / D2F_ERR_INVALID (a gain or
 *  limit out of its range, `frame` not a rotation). `why` (may be NULL) gets a one-line reason. */
d2f_status d2f_cartesian_impedance_check(const d2f_cartesian_impedance* gains, d2f_error* why);

/** Computes tau (dof doubles) from the Jacobian (6×dof, row-major, rows [v; ω] of the TCP in the
 *  base frame), the pose error e (6), the twist error ė (6), q, qd and the posture q_n (dof each).
 *  Returns D2F_CLAMPED when the force, moment or a torque clamp acted; errors as
 *  d2f_cartesian_impedance_check, D2F_ERR_NULL and D2F_ERR_NOT_FINITE (an input or the torque);
 *  outputs are untouched on error. Never allocates, locks or throws. */
d2f_status d2f_cartesian_impedance_torque(const d2f_cartesian_impedance* gains, const double* jacobian,
                                          const double* pose_error, const double* twist_error, const double* q,
                                          const double* qd, const double* q_null, double* tau_out);

/* ---- a compliant pull about a joint (a door's hinge, a drawer's slide) ----------------------------- */

/** The joint a pull moves the part about. */
typedef enum d2f_joint_kind { D2F_JOINT_REVOLUTE = 1, D2F_JOINT_PRISMATIC = 2 } d2f_joint_kind;

/** Largest travel |q_goal − q_start| of a pull: a revolute joint [rad], a prismatic one [m]. */
#define D2F_MAX_PULL_TRAVEL_RAD 6.283185307179586
#define D2F_MAX_PULL_TRAVEL_M 2.0
/** Largest lead of the reference over the measured opening: [rad], [m]. */
#define D2F_MAX_PULL_LEAD_RAD 0.5
#define D2F_MAX_PULL_LEAD_M 0.1

/** What a controller needs to open a door or a drawer the way d2f's Bullet arm does (d2f.tasks.compliant,
 *  the Jain & Kemp door opener): the joint estimated from the 3D object flow, the hand's grasp on the
 *  part, the opening to reach, and the Cartesian impedance to pull with. Each tick: measure the opening
 *  from the TCP (d2f_pull_opening), command the reference a little ahead of it (at most `lead`, towards
 *  `q_goal`) with d2f_pull_reference, and turn the pose error into torques with
 *  d2f_cartesian_impedance_torque, `gains.frame` set to the reference's frame. The plan's joint
 *  trajectory is the posture (q_null) along the way. Stiffness and damping are in the arc's frame:
 *  [along the motion, across it, along the joint axis] for force, the same axes for moment. */
typedef struct d2f_pull {
  int kind;           /**< d2f_joint_kind */
  double axis[3];     /**< the joint's direction (base frame), unit within 1e-6; opening is positive about / along it */
  double origin[3];   /**< a point on a revolute joint's axis [m] (finite; unused by a prismatic one) */
  double grasp[16];   /**< the TCP pose (base frame, row-major rigid transform) holding the part at q_start */
  double q_start;     /**< the part's opening when grasped [rad or m] */
  double q_goal;      /**< the opening to reach (the dream's final opening) [rad or m] */
  double lead;        /**< how far the reference runs ahead of the measured opening, in (0, D2F_MAX_PULL_LEAD_*] */
  d2f_cartesian_impedance gains; /**< gains.dof is the trajectory's; gains.frame is ignored (set per tick) */
} d2f_pull;

/** Checks a pull: D2F_OK, or D2F_ERR_INVALID / D2F_ERR_SIZE with a one-line reason in `why` (a gain or
 *  limit out of range as d2f_cartesian_impedance_check, an unknown kind, an axis not of unit length, a
 *  grasp that is not a rigid transform, a travel or lead out of range, a value not finite). */
d2f_status d2f_pull_check(const d2f_pull* pull, d2f_error* why);

/** The TCP reference at the part's opening `opening` [rad or m]: the grasp moved about the joint by
 *  opening − q_start (pose_out, 16 doubles row-major), and the task frame there (frame_out, 9 doubles
 *  row-major, columns [along the motion, across it, the axis]; NULL to skip). The opening is clamped to
 *  [q_start, q_goal] (then D2F_CLAMPED). Errors as d2f_pull_check, D2F_ERR_NULL, D2F_ERR_NOT_FINITE.
 *  Never allocates, locks or throws. */
d2f_status d2f_pull_reference(const d2f_pull* pull, double opening, double* pose_out, double* frame_out);

/** The part's opening [rad or m] measured from the TCP position (3 doubles, base frame): q_start plus
 *  the TCP's progress from the grasp about (or along) the joint. Never allocates, locks or throws. */
d2f_status d2f_pull_opening(const d2f_pull* pull, const double* tcp_position, double* opening_out);

/** A copy of `traj` that carries `pull` (its gains.dof must be the trajectory's dof; checked with
 *  d2f_pull_check). Saved as version 2 of the trajectory file. Returns NULL on failure. */
d2f_trajectory* d2f_trajectory_with_pull(const d2f_trajectory* traj, const d2f_pull* pull, d2f_error* err);

/** 1 when the trajectory carries a pull, 0 when not (or NULL). */
int d2f_trajectory_has_pull(const d2f_trajectory* traj);

/** Copies the trajectory's pull into `out`: D2F_OK, D2F_ERR_NULL, or D2F_ERR_INVALID when it has none. */
d2f_status d2f_trajectory_pull(const d2f_trajectory* traj, d2f_pull* out);

/* ---- stale-command watchdog ----------------------------------------------------------------------- */

typedef struct d2f_watchdog {
  double timeout;     /**< [s] */
  double last_feed;   /**< time of the last fresh command [s] */
  int fed;            /**< 0 until the first feed */
} d2f_watchdog;

/** Starts a watchdog with the given timeout (> 0). */
d2f_status d2f_watchdog_init(d2f_watchdog* w, double timeout);
/** Records a fresh command at time `now` [s]. */
d2f_status d2f_watchdog_feed(d2f_watchdog* w, double now);
/** D2F_OK while the last feed is at most `timeout` old; D2F_ERR_STALE otherwise (or never fed). */
d2f_status d2f_watchdog_check(const d2f_watchdog* w, double now);

/* ---- handing a new plan to a running loop ----------------------------------------------------------- */

/** A single-producer single-consumer hand-over of trajectories: a planning thread publishes, the
 *  real-time thread picks the newest up at a tick boundary without blocking; replaced trajectories go
 *  back to the producer to be freed outside the tick. */
typedef struct d2f_slot d2f_slot;

d2f_slot* d2f_slot_create(void);
/** Producer: hands `traj` over (the slot owns it). A plan published but not yet picked up is freed and
 *  replaced. Also frees plans the consumer has retired. */
d2f_status d2f_slot_publish(d2f_slot* slot, d2f_trajectory* traj);
/** Producer: frees plans the consumer has retired. */
void d2f_slot_collect(d2f_slot* slot);
/** Consumer (real time): switches to the newest published plan, if any; returns 1 if it switched,
 *  0 if not (also when the previous plan still waits to be collected: it retries next tick). */
int d2f_slot_update(d2f_slot* slot);
/** Consumer: the active plan (NULL before the first switch). */
const d2f_trajectory* d2f_slot_active(const d2f_slot* slot);
/** Frees the slot and every plan it holds. Call when neither side uses it any more. */
void d2f_slot_destroy(d2f_slot* slot);

#ifdef __cplusplus
}
#endif

#endif /* D2F_CONTROL_H */

"""The compliance of a pull about a joint (a door's hinge, a drawer's slide): the Cartesian impedance and
limits d2f's Bullet arm pulls with (`d2f.tasks.compliant`), and the same as a controller file carries it
(``plan.d2ftraj`` version 2, ``d2f_pull`` in ``<d2f/control.h>``) for a real arm to pull the same way.
Stiff along the arc, soft across it (Jain & Kemp's door opener), a force limit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from d2f import _core

__all__ = ["PullGains", "controller_pull"]


@dataclass(frozen=True)
class PullGains:
    """The pull's impedance and its limits (SI units). Stiffness/damping triples are [along the arc,
    across it (radial / sideways), along the joint axis]."""

    stiffness: tuple = (900.0, 400.0, 400.0)       # [N/m] about a hinge
    damping: tuple = (60.0, 40.0, 40.0)            # [N s/m]
    # along a slide: no arc to slide onto, and a handle pinched near an edge squeezes the fingers out
    # of it under a soft hand (measured: a drawer's grasp lost in 0.17 s at 400 N/m across)
    slide_stiffness: tuple = (1200.0, 1500.0, 1500.0)
    slide_damping: tuple = (80.0, 90.0, 90.0)
    rot_stiffness: float = 40.0                    # [N m/rad]
    rot_damping: float = 1.0                       # [N m s/rad]
    force_limit: float = 25.0                      # [N]
    moment_limit: float = 4.0                      # [N m]
    nullspace_stiffness: float = 15.0              # [N m/rad] towards the plan's posture
    nullspace_damping: float = 1.5                 # [N m s/rad]
    limit_margin: float = 0.2                      # [rad] joints nearer their limits than this are pushed back
    limit_stiffness: float = 40.0                  # [N m/rad] by this much per rad inside the margin
    joint_torque_limit: float = 60.0               # [N m]
    speed_rad: float = 0.35                        # reference speed of a revolute pull [rad/s]
    speed_m: float = 0.06                          # of a prismatic pull [m/s]
    lead_rad: float = 0.12                         # the reference's most lead over the measured progress
    lead_m: float = 0.025
    slip_width_m: float = 0.008                    # the fingers forced open by this much: a slip

    def impedance(self, frame: np.ndarray, dof: int, slide: bool = False):
        k, d = (self.slide_stiffness, self.slide_damping) if slide else (self.stiffness, self.damping)
        return _core.CartesianImpedance(frame, [*k, *(3 * [self.rot_stiffness])], [*d, *(3 * [self.rot_damping])],
                                        self.force_limit, self.moment_limit, self.nullspace_stiffness,
                                        self.nullspace_damping, [self.joint_torque_limit] * dof)

    def controller(self, dof: int, slide: bool = False):
        """The gains as a controller file carries them (`_core.CartesianImpedance`; its frame unused)."""
        return self.impedance(np.eye(3), dof, slide)


def controller_pull(articulation, grasp: np.ndarray, dof: int, gains: PullGains | None = None, q_start: float = 0.0) -> dict:
    """The ``d2f_pull`` a controller file carries for pulling the part about ``articulation`` (a
    `d2f.flow.articulation` joint model: kind, axis, origin, q_final) from the TCP pose ``grasp`` (4, 4,
    robot base frame; the part at opening ``q_start``) to the model's final opening, with ``gains``
    (default `PullGains`): keyword arguments of `_core.ControllerTrajectory.with_pull`. ValueError for a
    joint that is neither revolute nor prismatic."""
    g = gains or PullGains()
    kind = str(articulation.kind)
    if kind not in ("revolute", "prismatic"):
        raise ValueError(f"a pull needs a revolute or prismatic joint, the flow's model is {kind!r}")
    axis = np.asarray(articulation.axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    slide = kind == "prismatic"
    origin = np.zeros(3) if articulation.origin is None else np.asarray(articulation.origin, dtype=np.float64)
    return {"kind": kind, "axis": axis, "origin": origin, "grasp": np.asarray(grasp, dtype=np.float64),
            "q_start": float(q_start), "q_goal": float(articulation.q_final),
            "lead": g.lead_m if slide else g.lead_rad, "gains": g.controller(dof, slide)}

"""Grasp selection (paper appendix "Grasp Selection").

"If the predicted thumb position comes within 2cm of a proposed grasp, then such a grasp at the
earliest timestep is chosen. [...] In such cases [no grasp near the thumb], Dream2Flow defaults to a
heuristic of selecting the closest grasp to the points on the movable part."
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GraspChoice", "select_grasp"]


@dataclass(frozen=True)
class GraspChoice:
    index: int  # into the candidates
    reason: str  # "thumb" or "movable_part"
    timestep: int | None  # the thumb's frame, when chosen by the thumb
    distance: float  # [m] to the thumb or to the nearest movable point


def select_grasp(grasp_positions, thumb=None, movable_points=None, radius: float = 0.02, tie_m: float = 0.0) -> GraspChoice:
    """Choose among grasp candidates given by their TCP positions (G, 3) [m].

    ``thumb`` (T, 3) [m], NaN where the hand was not seen: the first frame t at which some grasp is
    within ``radius`` (paper: 2 cm) of the thumb decides, and the nearest such grasp wins.
    Otherwise ``movable_points`` (n, 3): the grasp nearest to any of them wins; with ``tie_m`` > 0,
    the grasps within ``tie_m`` of that nearest distance tie (e.g. all lie on the part), and the one
    passing closest to the thumb track wins (the hand is still the best hint of where to hold).
    Raises ValueError when there is no candidate, or neither a thumb near a grasp nor movable points.
    """
    g = np.asarray(grasp_positions, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] != 3 or len(g) == 0:
        raise ValueError(f"expected grasp positions of shape (G, 3) with G >= 1, got {g.shape}")
    if not np.isfinite(g).all():
        raise ValueError("grasp positions must be finite")
    if thumb is not None:
        th = np.asarray(thumb, dtype=np.float64)
        if th.ndim != 2 or th.shape[1] != 3:
            raise ValueError(f"expected thumb of shape (T, 3), got {th.shape}")
        for t, p in enumerate(th):
            if not np.isfinite(p).all():
                continue
            d = np.linalg.norm(g - p, axis=1)
            if d.min() <= radius:
                i = int(d.argmin())
                return GraspChoice(index=i, reason="thumb", timestep=t, distance=float(d[i]))
    if movable_points is None or len(movable_points) == 0:
        raise ValueError(f"no grasp lies within {radius} m of the thumb and no movable points were given")
    m = np.asarray(movable_points, dtype=np.float64)
    m = m[np.isfinite(m).all(axis=1)]
    if len(m) == 0:
        raise ValueError("the movable points are all NaN")
    d = np.linalg.norm(g[:, None, :] - m[None, :, :], axis=2).min(axis=1)
    i = int(d.argmin())
    if tie_m > 0 and thumb is not None:
        th = np.asarray(thumb, dtype=np.float64)
        th = th[np.isfinite(th).all(axis=1)]
        tied = np.nonzero(d <= d[i] + tie_m)[0]
        if len(th) and len(tied) > 1:
            near = np.linalg.norm(g[tied, None, :] - th[None, :, :], axis=2).min(axis=1)
            i = int(tied[near.argmin()])
    return GraspChoice(index=i, reason="movable_part", timestep=None, distance=float(d[i]))

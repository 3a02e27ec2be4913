"""The push primitive and its contact-making sampler (paper Sec. III-C and appendix "Push-T Planning
Details": "r push skill parameters are randomly sampled such that all pushes will make contact with
the object of interest at different points and directions").

A push is (c_x, c_y) the pusher's start on the table [m], (dir_x, dir_y) a unit direction and the
distance d [m] the pusher travels (`d2f.sim.World.push`). The sampler picks a random point inside the
T's footprint and a random direction, starts the pusher on the line through that point, backed off
until its disk clears the footprint by a margin, and pushes through the contact by a random depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from d2f.pusht.shape import TShape

__all__ = ["Push", "contact_distance", "sample_pushes"]


@dataclass(frozen=True)
class Push:
    """One push: start (c_x, c_y) [m], unit direction (dir_x, dir_y), distance [m]."""

    c_x: float
    c_y: float
    dir_x: float
    dir_y: float
    distance: float

    def as_array(self) -> np.ndarray:
        return np.array([self.c_x, self.c_y, self.dir_x, self.dir_y, self.distance])

    @classmethod
    def from_array(cls, a) -> "Push":
        a = np.asarray(a, dtype=np.float64).reshape(-1)
        if a.shape != (5,) or not np.isfinite(a).all():
            raise ValueError(f"expected 5 finite push values (c_x, c_y, dir_x, dir_y, distance), got {a}")
        return cls(*(float(v) for v in a))

    def execute(self, world, on_step=None, every: int = 8):
        """Runs it with ``world.push``; returns the `PushResult`. ``on_step()``, if given, is called
        every ``every`` physics steps while the pusher moves (8: 30 Hz of the 240 Hz physics)."""
        if on_step is None:
            return world.push(c_x=self.c_x, c_y=self.c_y, dir_x=self.dir_x, dir_y=self.dir_y, distance=self.distance)
        return world.push(c_x=self.c_x, c_y=self.c_y, dir_x=self.dir_x, dir_y=self.dir_y, distance=self.distance,
                          on_step=on_step, every=int(every))


def _pushes(pushes) -> np.ndarray:
    p = np.atleast_2d(np.asarray(pushes, dtype=np.float64))
    if p.ndim != 2 or p.shape[1] != 5:
        raise ValueError(f"expected pushes of shape (R, 5), got {np.shape(pushes)}")
    return p


def contact_distance(shape: TShape, pose, pushes, radius: float | None = None, step: float = 5e-4,
                     reach: float = 0.4) -> np.ndarray:
    """(R,) distance [m] the pusher travels along each push before its disk touches the footprint at
    ``pose`` (x, y, yaw); inf where the line of the push never comes within the disk's radius within
    ``reach``. Resolution ``step``."""
    p = _pushes(pushes)
    r = shape.pusher_radius if radius is None else radius
    s = np.arange(0.0, reach + step, step)
    q = p[:, None, :2] + s[None, :, None] * p[:, None, 2:4]
    touch = shape.distance(pose, q) <= r
    hit = touch.any(axis=1)
    return np.where(hit, s[np.argmax(touch, axis=1)], np.inf)


def sample_pushes(shape: TShape, pose, n: int, seed: int = 0, *, depth=(0.005, 0.06), margin: float = 0.01,
                  step: float = 1e-3) -> np.ndarray:
    """(n, 5) pushes that all make contact with the T at ``pose`` (x, y, yaw): the line of each push
    goes through a uniformly drawn point of the footprint, along a uniformly drawn direction; the
    pusher starts where its disk clears the footprint by ``margin`` [m] and pushes ``depth`` [m]
    (uniform in the range) past the first contact."""
    if n < 1:
        raise ValueError(f"expected n >= 1, got {n}")
    if not 0 <= depth[0] <= depth[1]:
        raise ValueError(f"expected depth as (low, high) with 0 <= low <= high, got {depth}")
    rng = np.random.default_rng(seed)
    area = 4 * shape.halves.prod(axis=1)
    k = rng.choice(len(area), size=n, p=area / area.sum())
    local = shape.centres[k] + (rng.random((n, 2)) * 2 - 1) * shape.halves[k]
    x, y, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    target = np.array([x, y]) + local @ np.array([[c, s], [-s, c]])
    theta = rng.uniform(-np.pi, np.pi, n)
    u = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    # back off along -u until the disk clears the footprint (T is at most ~0.25 m across)
    back = np.arange(0.0, 0.4, step)
    q = target[:, None, :] - back[None, :, None] * u[:, None, :]
    clear = shape.distance(pose, q) > shape.pusher_radius + margin
    s0 = back[np.argmax(clear, axis=1)]
    start = target - s0[:, None] * u
    out = np.concatenate([start, u, np.zeros((n, 1))], axis=1)
    contact = contact_distance(shape, pose, out, step=step / 2)
    out[:, 4] = contact + rng.uniform(depth[0], depth[1], n)
    return out

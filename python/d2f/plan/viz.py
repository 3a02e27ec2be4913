"""A picture of a plan: each joint's position against time, with its limits (issue 17)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2f.plan.plan import Plan


def plot_plan(path: str | Path, plan: Plan, lower=None, upper=None) -> None:
    """A PNG of ``plan``'s joint positions [rad] over time [s], one panel per joint, the limits
    ``lower``/``upper`` (N,) [rad] drawn dashed and a joint within 2 % of its range from a limit
    marked; written atomically. ValueError for limits of the wrong size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from d2f._atomic import atomic_path

    q, t = plan.waypoints, plan.times
    N = q.shape[1]
    lo = None if lower is None else np.asarray(lower, dtype=np.float64).ravel()
    hi = None if upper is None else np.asarray(upper, dtype=np.float64).ravel()
    for name, v in (("lower", lo), ("upper", hi)):
        if v is not None and v.shape != (N,):
            raise ValueError(f"expected {name} limits for {N} joints, got shape {v.shape}")
    cols = 2 if N > 3 else 1
    rows = int(np.ceil(N / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(9, 1.6 * rows + 0.8), dpi=100, sharex=True, squeeze=False)
    for j in range(rows * cols):
        ax = axes[j // cols][j % cols]
        if j >= N:
            ax.axis("off")
            continue
        ax.plot(t, q[:, j], color="C0", lw=1.2, label="plan")
        if lo is not None and hi is not None and np.isfinite(lo[j]) and np.isfinite(hi[j]):
            ax.axhline(lo[j], color="C3", ls="--", lw=0.8, label="limits")
            ax.axhline(hi[j], color="C3", ls="--", lw=0.8)
            near = np.minimum(q[:, j] - lo[j], hi[j] - q[:, j]) < 0.02 * (hi[j] - lo[j])
            if near.any():
                ax.plot(t[near], q[near, j], "o", color="C3", ms=2, label="within 2 % of a limit")
        ax.set_ylabel(f"{plan.joint_names[j]}\n[rad]", fontsize=7)
        ax.tick_params(labelsize=7)
        if j == 0:
            ax.legend(fontsize=6, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]", fontsize=8)
    fig.suptitle(f"joint plan: {len(t)} waypoints, {plan.duration:.2f} s ({plan.status})", fontsize=9)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)

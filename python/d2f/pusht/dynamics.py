"""Push dynamics models behind one interface (paper Sec. IV, dynamics ablation: particle, pose, heuristic).

Every model predicts where the T-block's points go under a push:

    model.predict(xyz, push) -> (N, 3)              # xyz (N, 3) [m] the T's particles, push (5,)
    model.predict_batch(xyz, pushes) -> (R, N, 3)   # the planner's r candidates at once

* `HeuristicModel` — paper: "translates the points of the T-block in the direction and amount of the
  push without any rotation": by the part of the pusher's travel after its disk first reaches a point.
* `PoseModel` — paper: "takes in the block pose and push skill parameters and predicts the delta pose of
  the T-block": a small torch MLP. ``inputs="world"`` is that form (``d2f pusht … pose``);
  ``inputs="block-frame"`` (``pose-block``, ours, stronger) gives it the push in the block's frame and
  reads the pose change in it. The block's pose is fitted to the particles by correspondence with
  their body-frame positions (`PoseModel.track`), so the same particles the planner tracks carry the
  prediction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2f._extras import require
from d2f.pusht.shape import wrap_angle

__all__ = ["CHECKPOINT_DIR", "MODELS", "DynamicsModel", "HeuristicModel", "PoseModel", "fit_pose2d", "load_model",
           "push_in_frame", "train_model"]

MODELS = ("heuristic", "pose", "pose-block", "particle")  # the dynamics models by name (`load_model`)
CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"  # the shipped checkpoints: read, never written


def _xyz(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or len(a) == 0:
        raise ValueError(f"expected xyz of shape (N, 3) with N > 0, got {a.shape}")
    return a


def _pushes(p) -> np.ndarray:
    p = np.atleast_2d(np.asarray(p.as_array() if hasattr(p, "as_array") else p, dtype=np.float64))
    if p.ndim != 2 or p.shape[1] != 5 or not np.isfinite(p).all():
        raise ValueError(f"expected finite pushes of shape (R, 5), got {p.shape}")
    return p


class DynamicsModel:
    """Interface: ``predict_batch`` is the one to implement; ``predict`` is one push of it."""

    name = "base"

    def predict(self, xyz, push) -> np.ndarray:
        return self.predict_batch(xyz, _pushes(push))[0]

    def predict_batch(self, xyz, pushes) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


class HeuristicModel(DynamicsModel):
    """Translate all points along the push by (distance − travel to first contact), no rotation.

    ``radius`` [m] is the pusher's radius plus half a particle spacing, since particles sample the
    surface only every 1.5 cm (default 0.012 + 0.0075)."""

    name = "heuristic"

    def __init__(self, radius: float = 0.012 + 0.0075):
        self.radius = float(radius)

    def contact_travel(self, xyz, pushes) -> np.ndarray:
        """(R,) pusher travel [m] before its disk reaches the first point; inf where it never does."""
        xy = _xyz(xyz)[:, :2]
        p = _pushes(pushes)
        d = xy[None, :, :] - p[:, None, :2]
        u = p[:, None, 2:4] / np.linalg.norm(p[:, 2:4], axis=1)[:, None, None]
        along = (d * u).sum(axis=2)
        perp = np.abs(d[..., 0] * u[..., 1] - d[..., 1] * u[..., 0])
        hit = (perp <= self.radius) & (along >= 0)
        s = np.where(hit, along - np.sqrt(np.maximum(self.radius ** 2 - perp ** 2, 0.0)), np.inf)
        return s.min(axis=1)

    def predict_batch(self, xyz, pushes) -> np.ndarray:
        xyz = _xyz(xyz)
        p = _pushes(pushes)
        move = np.maximum(p[:, 4] - self.contact_travel(xyz, p), 0.0)  # inf travel -> 0
        u = p[:, 2:4] / np.linalg.norm(p[:, 2:4], axis=1)[:, None]
        out = np.repeat(xyz[None], len(p), axis=0)
        out[:, :, :2] += (move[:, None] * u)[:, None, :]
        return out


def fit_pose2d(body_xy, world_xy) -> np.ndarray:
    """(x, y, yaw) of the planar rigid transform taking body points (N,2) to world points (N,2)
    (least squares, corresponding rows)."""
    a = np.asarray(body_xy, dtype=np.float64)[:, :2]
    b = np.asarray(world_xy, dtype=np.float64)[:, :2]
    ca, cb = a.mean(0), b.mean(0)
    H = (a - ca).T @ (b - cb)
    yaw = np.arctan2(H[0, 1] - H[1, 0], H[0, 0] + H[1, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    t = cb - np.array([[c, -s], [s, c]]) @ ca
    return np.array([t[0], t[1], yaw])


def push_in_frame(pose, pushes) -> np.ndarray:
    """(R, 5) pushes expressed in the block frame at ``pose`` ((3,) for all, or (R, 3) one each):
    local start (2), local direction (2), distance."""
    p = _pushes(pushes)
    pose = np.broadcast_to(np.asarray(pose, dtype=np.float64), (len(p), 3))
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = p[:, 0] - pose[:, 0], p[:, 1] - pose[:, 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, c * p[:, 2] + s * p[:, 3], -s * p[:, 2] + c * p[:, 3],
                     p[:, 4]], axis=1)


def pose_delta_in_frame(before, after) -> np.ndarray:
    """(…, 3) pose change (dx, dy, dyaw) in the frame of ``before`` (both (…, 3) poses)."""
    before, after = np.asarray(before, float), np.asarray(after, float)
    c, s = np.cos(before[..., 2]), np.sin(before[..., 2])
    dx, dy = after[..., 0] - before[..., 0], after[..., 1] - before[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(after[..., 2] - before[..., 2])], axis=-1)


def apply_pose_delta(pose, delta) -> np.ndarray:
    """Poses (…, 3) after a pose change given in the block frame (inverse of `pose_delta_in_frame`)."""
    pose, delta = np.asarray(pose, float), np.asarray(delta, float)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    return np.stack([pose[..., 0] + c * delta[..., 0] - s * delta[..., 1],
                     pose[..., 1] + s * delta[..., 0] + c * delta[..., 1],
                     wrap_angle(pose[..., 2] + delta[..., 2])], axis=-1)


POSE_INPUTS = ("block-frame", "world")


def _pose_io(pose, pushes, inputs: str) -> np.ndarray:
    """Network inputs: ``block-frame`` the push in the block's frame (5); ``world`` the paper's plain
    "block pose and push skill parameters": x, y, cos yaw, sin yaw and the 5 push values (9)."""
    if inputs == "block-frame":
        return push_in_frame(pose, pushes)
    p = _pushes(pushes)
    pose = np.broadcast_to(np.asarray(pose, dtype=np.float64), (len(p), 3))
    return np.c_[pose[:, :2], np.cos(pose[:, 2]), np.sin(pose[:, 2]), p]


def _mlp(n_in: int, n_out: int, hidden: int, layers: int):
    import torch.nn as nn

    mods, d = [], n_in
    for _ in range(layers):
        mods += [nn.Linear(d, hidden), nn.SiLU()]
        d = hidden
    mods.append(nn.Linear(d, n_out))
    return nn.Sequential(*mods)


class PoseModel(DynamicsModel):
    """Block pose + push -> pose change, a torch MLP. ``inputs="block-frame"`` (default) gives it the
    push in the block's frame and reads the change in that frame (on a flat table the response depends
    on the relative push only); ``inputs="world"`` is the paper's plain form, pose and push as they
    are, change in world axes.

    Build with `PoseModel.train_on` or `PoseModel.load`; call `track(body_points)` with the tracked
    particles' body-frame positions (N,3) before predicting."""

    name = "pose"

    def __init__(self, net, stats: dict, meta: dict | None = None):
        self.net = net.eval()
        self.stats = {k: np.asarray(v, dtype=np.float64) for k, v in stats.items()}
        self.meta = dict(meta or {})
        self.inputs = self.meta.get("inputs", "block-frame")
        self.body = None

    def track(self, body_points) -> "PoseModel":
        self.body = _xyz(body_points)
        return self

    def predict_pose_delta(self, pose, pushes) -> np.ndarray:
        import torch

        x = (_pose_io(pose, pushes, self.inputs) - self.stats["x_mean"]) / self.stats["x_std"]
        with torch.no_grad():
            y = self.net(torch.as_tensor(x, dtype=torch.float32)).numpy().astype(np.float64)
        y = y * self.stats["y_std"] + self.stats["y_mean"]
        if self.inputs == "world":  # back into the block frame
            y = pose_delta_in_frame(np.broadcast_to(pose, y.shape), np.asarray(pose) + y)
        return y

    def predict_batch(self, xyz, pushes) -> np.ndarray:
        xyz = _xyz(xyz)
        if self.body is None or len(self.body) != len(xyz):
            raise ValueError("PoseModel needs track(body_points) with one body-frame point per particle first")
        pose = fit_pose2d(self.body, xyz)
        new = apply_pose_delta(pose, self.predict_pose_delta(pose, pushes))  # (R, 3)
        c, s = np.cos(new[:, 2]), np.sin(new[:, 2])
        bx, by = self.body[:, 0], self.body[:, 1]
        out = np.empty((len(new), len(xyz), 3))
        out[..., 0] = new[:, 0, None] + c[:, None] * bx - s[:, None] * by
        out[..., 1] = new[:, 1, None] + s[:, None] * bx + c[:, None] * by
        out[..., 2] = xyz[None, :, 2]
        return out

    @classmethod
    def train_on(cls, pose_before, pose_after, pushes, *, epochs: int = 300, hidden: int = 128, layers: int = 3,
                 lr: float = 2e-3, seed: int = 0, batch: int = 128, inputs: str = "block-frame", log=None) -> "PoseModel":
        """Fits the MLP to transitions (pose before (M,3), after (M,3), push (M,5)); MSE on the
        standardised pose change. Seeded."""
        torch = require("torch", "pusht", "training Push-T's pose dynamics")

        torch.manual_seed(seed)
        if inputs not in POSE_INPUTS:
            raise ValueError(f"expected inputs in {POSE_INPUTS}, got {inputs!r}")
        pose_before, pose_after = np.asarray(pose_before, np.float64), np.asarray(pose_after, np.float64)
        x = _pose_io(pose_before, pushes, inputs)
        y = pose_delta_in_frame(pose_before, pose_after)
        if inputs == "world":
            y = np.c_[pose_after[:, :2] - pose_before[:, :2], wrap_angle(pose_after[:, 2] - pose_before[:, 2])]
        stats = {"x_mean": x.mean(0), "x_std": x.std(0) + 1e-6, "y_mean": y.mean(0), "y_std": y.std(0) + 1e-6}
        X = torch.as_tensor((x - stats["x_mean"]) / stats["x_std"], dtype=torch.float32)
        Y = torch.as_tensor((y - stats["y_mean"]) / stats["y_std"], dtype=torch.float32)
        net = _mlp(x.shape[1], 3, hidden, layers)
        opt = torch.optim.Adam(net.parameters(), lr=lr)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
        gen = torch.Generator().manual_seed(seed)
        losses = []
        for epoch in range(epochs):
            perm = torch.randperm(len(X), generator=gen)
            total = 0.0
            for i in range(0, len(X), batch):
                idx = perm[i:i + batch]
                loss = ((net(X[idx]) - Y[idx]) ** 2).mean()
                opt.zero_grad()
                loss.backward()
                opt.step()
                total += loss.item() * len(idx)
            sched.step()
            losses.append(total / len(X))
            if log and (epoch % 50 == 0 or epoch == epochs - 1):
                log(f"pose model epoch {epoch}: loss {losses[-1]:.4f}")
        model = cls(net, stats, {"hidden": hidden, "layers": layers, "epochs": epochs, "seed": seed, "lr": lr,
                                 "inputs": inputs})
        model.losses = losses
        return model

    def save(self, path) -> None:
        """Writes the checkpoint atomically (torch state + stats + meta)."""
        import torch

        from d2f._atomic import atomic_path

        with atomic_path(path) as tmp:
            torch.save({"kind": "pose", "state": self.net.state_dict(),
                        "stats": {k: v.tolist() for k, v in self.stats.items()}, "meta": self.meta}, tmp)

    @classmethod
    def load(cls, path) -> "PoseModel":
        torch = require("torch", "pusht", "loading a Push-T pose dynamics checkpoint")

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no pose-model checkpoint at {path}; make one with `d2f pusht train --model pose`")
        ck = torch.load(path, map_location="cpu", weights_only=True)
        if ck.get("kind") != "pose":
            raise ValueError(f"{path} is a {ck.get('kind')!r} checkpoint, expected 'pose'")
        n_in = 9 if ck["meta"].get("inputs") == "world" else 5
        net = _mlp(n_in, 3, ck["meta"]["hidden"], ck["meta"]["layers"])
        net.load_state_dict(ck["state"])
        return cls(net, ck["stats"], ck["meta"])


# --- the models by name (d2f pusht, d2f eval/run --task push_t) -------------------------------------

def _inputs(name: str) -> str:
    return "world" if name == "pose" else "block-frame"


def load_model(name: str, checkpoint_dir=None) -> DynamicsModel:
    """A dynamics model by name (`MODELS`); learned ones from ``checkpoint_dir`` (default: the shipped
    checkpoints, `CHECKPOINT_DIR`). FileNotFoundError for a missing checkpoint, ValueError for one that
    cannot be read or holds another model."""
    if name not in MODELS:
        raise ValueError(f"expected a dynamics model in {MODELS}, got {name!r}")
    d = Path(checkpoint_dir) if checkpoint_dir else CHECKPOINT_DIR
    if checkpoint_dir and not d.is_dir():
        raise FileNotFoundError(f"--checkpoint-dir {d} is not a folder")
    from d2f._extras import MissingExtra

    try:
        return _load_model(name, d)
    except (FileNotFoundError, ValueError, MissingExtra):  # MissingExtra: "install d2f[pusht]", as it is
        raise
    except Exception as e:  # noqa: BLE001 - a corrupt or foreign checkpoint file is bad input, not a crash
        raise ValueError(f"cannot read the {name!r} checkpoint in {d}: {type(e).__name__}: {e}") from None


def _load_model(name: str, d: Path) -> DynamicsModel:
    if name == "heuristic":
        return HeuristicModel()
    if name in ("pose", "pose-block"):
        model = PoseModel.load(d / f"{name}.pt")
        if model.inputs != _inputs(name):
            raise ValueError(f"{d / (name + '.pt')} holds a pose model with {model.inputs!r} inputs; {name!r} needs "
                             f"{_inputs(name)!r} (retrain with `d2f pusht train --model {name}`)")
        model.name = name
        return model
    from d2f.pusht.particle_model import ParticleModel

    return ParticleModel.load(d / "particle.pt")


# the arrays of a transitions file (`d2f.pusht.data`) each learned model trains on
TRAINING_KEYS = {"pose": ("pose_before", "pose_after", "push"), "pose-block": ("pose_before", "pose_after", "push"),
                 "particle": ("offsets", "feats", "xyz_after", "is_object", "push", "pose_before")}


def train_model(name: str, data: dict, *, seed: int = 0, epochs: int | None = None, width: int = 32, blocks: int = 2,
                log=None) -> DynamicsModel:
    """Trains the learned model ``name`` ("pose", "pose-block" or "particle") on collected transitions
    (`d2f.pusht.data.load_transitions`); ``epochs`` default 300 (pose models), 30 (particle); ``width``
    and ``blocks``: the particle model's feature width and attention blocks. ValueError for another
    name or transitions that lack the model's arrays (`TRAINING_KEYS`)."""
    if name not in TRAINING_KEYS:
        raise ValueError(f"expected a learned model in {tuple(TRAINING_KEYS)}, got {name!r}")
    missing = [k for k in TRAINING_KEYS[name] if k not in data]
    if missing:
        raise ValueError(f"the transitions lack {', '.join(missing)} (collected with --no-particles? the particle "
                         "model needs them)")
    if name in ("pose", "pose-block"):
        return PoseModel.train_on(data["pose_before"], data["pose_after"], data["push"], seed=seed, epochs=epochs or 300,
                                  inputs=_inputs(name), log=log)
    from d2f.pusht.particle_model import ParticleModel

    return ParticleModel.train_on(data, seed=seed, epochs=epochs or 30, width=width, blocks=blocks, log=log)

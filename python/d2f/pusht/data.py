"""Random-push transitions in the simulator (paper appendix "Particle Dynamics Model": "we collect 500
transitions of random pushing actions ... we track particle positions before and after the push by
using all objects' poses from the simulator").

Episodes start from the scene's random T pose (scene seed = ``seed`` + episode); each makes up to
``pushes_per_episode`` contact-making pushes (sampled against the T's footprint at its simulator pose —
privileged, for data only) and restarts early when the T leaves the platform. Particles are observed
from the four rendered cameras, the T's flagged by the renderer's segmentation; their positions after
the push are the privileged tracking: T particles moved by the T's simulator pose change, the rest
static. Its reads of the simulator go through `d2f.pusht.oracle` in the episode's oracle role
``"data"`` (`d2f.sim.oracle`, issue 12): training labels, never the pipeline at run time.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from d2f.pusht.oracle import tblock_pose
from d2f.pusht.particles import observe_particles
from d2f.pusht.pushes import Push, sample_pushes
from d2f.pusht.shape import TShape, pose2d

__all__ = ["collect_transitions", "load_transitions", "save_transitions"]

FORMAT = "d2f-pusht-transitions-1"


def _on_platform(shape: TShape, pose, margin: float = 0.03) -> bool:
    return bool(shape.platform_lower[0] + margin < pose[0] < shape.platform_upper[0] - margin
                and shape.platform_lower[1] + margin < pose[1] < shape.platform_upper[1] - margin)


def collect_transitions(n: int, seed: int = 0, *, scene="push_t", pushes_per_episode: int = 5,
                        particles: bool = True, log=None) -> dict:
    """``n`` transitions as a dict of arrays: pose_before/pose_after (n,3), push (n,5), episode (n,),
    and with ``particles``: feats (P,9) [xyz, rgb, normal] of all transitions' particles, xyz_after
    (P,3), is_object (P,) and offsets (n+1,) delimiting each transition's rows."""
    import d2f.sim
    from d2f.pusht.perception import Perception
    from d2f.sim.oracle import SimOracle

    if n < 1:
        raise ValueError(f"expected n >= 1, got {n}")
    shape = TShape.from_scene(scene)
    rng = np.random.default_rng(seed)
    out = {k: [] for k in ("pose_before", "pose_after", "push", "episode", "feats", "xyz_after", "is_object")}
    offsets = [0]
    episode, world, k = -1, None, pushes_per_episode
    sim = perception = None
    while len(out["push"]) < n:
        if world is None or k >= pushes_per_episode:
            episode += 1
            world, k = d2f.sim.World.from_scene(scene, seed=seed + episode), 0
            sim = SimOracle(world)
            perception = Perception(shape, oracle=sim, role="data")
        step = _transition(world, sim, perception, shape, rng, particles)
        k += 1
        if step is None:
            k = pushes_per_episode  # restart: the T left the board or the push did not run
            continue
        p0, p1, push, obs, T0, T1 = step
        out["pose_before"].append(p0)
        out["pose_after"].append(p1)
        out["push"].append(push)
        out["episode"].append(episode)
        if particles:
            after = obs.xyz.copy()
            m = obs.object
            after[m] = (np.c_[obs.xyz[m], np.ones(m.sum())] @ (T1 @ np.linalg.inv(T0)).T)[:, :3]
            out["feats"].append(np.c_[obs.xyz, obs.rgb, obs.normals].astype(np.float32))
            out["xyz_after"].append(after.astype(np.float32))
            out["is_object"].append(m)
            offsets.append(offsets[-1] + len(after))
        if log and len(out["push"]) % 50 == 0:
            log(f"collected {len(out['push'])}/{n} transitions ({episode + 1} episodes)")
    data = {k: np.asarray(out[k]) for k in ("pose_before", "pose_after", "push", "episode")}
    if particles:
        data.update(feats=np.concatenate(out["feats"]), xyz_after=np.concatenate(out["xyz_after"]),
                    is_object=np.concatenate(out["is_object"]), offsets=np.asarray(offsets, dtype=np.int64))
    return data


def _transition(world, sim, perception, shape: TShape, rng, particles: bool):
    """One random push in ``world`` (the T's poses read in the ``"data"`` role): (pose before, pose after, push,
    particles before, T before, T after), or None when the push did not run or the T left the board."""
    T0 = tblock_pose(sim, "data")
    p0 = pose2d(T0)
    push = sample_pushes(shape, p0, 1, seed=int(rng.integers(2 ** 31)))[0]
    obs = observe_particles(world, shape, seed=int(rng.integers(2 ** 31)), perception=perception) if particles else None
    res = Push.from_array(push).execute(world)
    T1 = tblock_pose(sim, "data")
    p1 = pose2d(T1)
    if str(res.status) != "ActionStatus.completed" or not _on_platform(shape, p1):
        return None
    return p0, p1, push, obs, T0, T1


def save_transitions(path, data: dict, meta: dict) -> None:
    """Writes ``data`` and ``meta`` (seed, command, ...) to an .npz atomically."""
    from d2f._atomic import atomic_path

    meta = {"format": FORMAT, "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **meta}
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **data)


def load_transitions(path, require: tuple[str, ...] = ()) -> tuple[dict, dict]:
    """(data, meta) from `save_transitions`. Raises FileNotFoundError / ValueError for a missing or foreign
    file, or one that lacks an array named in ``require`` (e.g. `d2f.pusht.dynamics.TRAINING_KEYS`)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no transitions file at {path}; make one with `d2f pusht collect`")
    from d2f._arrays import json_object, read_npz

    z = read_npz(path, f"a {FORMAT} file (.npz)")
    meta = json_object(z.pop("meta"), path, "transitions") if "meta" in z else {}
    if meta.get("format") != FORMAT:
        raise ValueError(f"{path} is not a {FORMAT} file (format {meta.get('format')!r})")
    missing = [k for k in require if k not in z]
    if missing:
        raise ValueError(f"{path} lacks {', '.join(missing)} (collected with --no-particles? the particle model needs them)")
    return z, meta

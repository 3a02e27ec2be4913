"""Issue 13: the flow's health verdict — the synthetic failures of the sim dreamer are flagged for
their reason, and the clean dreams stay usable."""

from __future__ import annotations

import numpy as np
import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.flow.health import assess  # noqa: E402


def _flow(task: str, seed: int, failure=None):
    from d2f.pipeline.flow import LocalizerSpec, make_localizer, perceive_flow
    from d2f.sim.oracle import SimOracle
    from d2f.sim.robot import observe
    from d2f.tasks.dreamer import SimDreamer
    from d2f.tasks.specs import task_spec

    world = sim.World.from_scene(task, seed)
    oracle = SimOracle(world)
    obs = observe(world)
    video = SimDreamer(task, seed, oracle=oracle, failure=failure).generate("", obs.rgb)
    loc = make_localizer(LocalizerSpec(point=oracle.click(task_spec(task).object)), obs)
    return video, perceive_flow(obs, video, loc, num_points=200, hand=False)


@pytest.mark.parametrize("task", ["bread_in_bowl", "open_oven", "open_drawer"])
def test_clean_dreams_are_usable(task):
    video, flow = _flow(task, 2)
    h = flow.provenance["health"]
    assert h["usable"] is True, h
    assert all(c["severity"] != "reject" for c in h["checks"].values())


@pytest.mark.parametrize("failure,check", [("morph", "morphing"), ("hallucinate", "hallucination"),
                                           ("camera", "camera_motion")])
def test_each_synthetic_failure_is_flagged_for_its_reason(failure, check):
    video, flow = _flow("bread_in_bowl", 2, failure)
    h = flow.provenance["health"]
    assert h["usable"] is False
    assert h["checks"][check]["severity"] == "reject", h
    assert h["checks"][check]["frames"] and min(h["checks"][check]["frames"]) >= len(video.frames) // 2 - 1
    rejected = {k for k, c in h["checks"].items() if c["severity"] == "reject"}
    assert rejected == {check}, rejected  # and for nothing else


def test_a_camera_pan_on_an_articulated_task_is_flagged():
    _, flow = _flow("open_drawer", 2, "camera")
    assert flow.provenance["health"]["checks"]["camera_motion"]["severity"] == "reject"


def test_run_refuses_an_unusable_flow_unless_forced():
    from d2f.tasks.run import RunOptions, run_task

    small = dict(frames=40, num_points=200, steps=24, rollout_fps=0, dream_failure="hallucinate")
    s = run_task("bread_in_bowl", 2, None, RunOptions(**small))
    assert s["stage"] == "flow" and "hallucination" in s["reason"] and "--force" in s["reason"]
    assert s["provenance"]["flow_health"]["usable"] is False and s["executed"] is False
    forced = run_task("bread_in_bowl", 2, None, RunOptions(force=True, **small))
    assert forced["stage"] != "flow" and forced["executed"] is True


def test_a_still_object_and_bad_shapes():
    frames = np.zeros((5, 48, 64, 3), np.uint8)
    frames[:, 10:30, 10:30] = 200
    tracks = np.tile(np.array([[15.0, 15.0], [25.0, 25.0], [20.0, 12.0], [12.0, 25.0], [22, 20], [18, 28]]), (5, 1, 1))
    mask = np.zeros((48, 64), bool)
    mask[10:30, 10:30] = True
    r = assess(frames, tracks, np.ones((5, 6), bool), mask)
    assert r.checks["motion"].severity == "reject" and not r.usable and "does not move" in r.reasons()[0]
    with pytest.raises(ValueError, match="tracks"):
        assess(frames, tracks[:, :3], np.ones((5, 6), bool), mask)
    with pytest.raises(ValueError, match="frames"):
        assess(frames[:1], tracks[:1], np.ones((1, 6), bool), mask)
    with pytest.raises(ValueError, match="mask"):
        assess(frames, tracks, np.ones((5, 6), bool), mask[:10])


def _moving_texture(T: int, still_from: int):
    """A textured 40×40 square sliding 3 px/frame on a flat grey image until ``still_from``, then at
    rest; queries on it, visible only for the first 10 frames (the tracker lost its face)."""
    rng = np.random.default_rng(0)
    tex = rng.integers(0, 255, (40, 40, 3), dtype=np.uint8)
    frames = np.full((T, 120, 200, 3), 128, np.uint8)
    x = [20 + 3 * min(t, still_from) for t in range(T)]
    for t in range(T):
        frames[t, 40:80, x[t]:x[t] + 40] = tex
    q = np.stack(np.meshgrid(np.arange(25, 56, 5.0), np.arange(45, 76, 5.0)), axis=-1).reshape(-1, 2)
    tracks = np.stack([q + [x[t] - 20, 0] for t in range(T)])
    vis = np.zeros((T, len(q)), bool)
    vis[:10] = True
    mask0 = np.zeros((120, 200), bool)
    mask0[40:80, 20:60] = True
    return frames, tracks, vis, mask0


def test_survival_rejects_a_lost_object_that_moves_on_but_not_one_at_rest():
    # lost at frame 10 of 40 while it keeps sliding: 30 frames without 6 points while it moves
    frames, tracks, vis, mask0 = _moving_texture(40, still_from=40)
    c = assess(frames, tracks, vis, mask0).checks["track_survival"]
    assert c.severity == "reject" and len(c.frames) == 30, c
    # the same loss, but the object comes to rest at frame 12: only frames 10-12 count (it moved there)
    frames, tracks, vis, mask0 = _moving_texture(40, still_from=12)
    c = assess(frames, tracks, vis, mask0).checks["track_survival"]
    assert c.severity == "warn" and len(c.frames) == 3 and "27 more while it rests" in c.reason, c

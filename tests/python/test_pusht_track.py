"""The ``tracked`` Push-T observation (issue 7; paper appendix "Push-T Planning Details"): points
tracked through each push in the task camera, lifted with depth, carried by the fitted planar motion."""

from __future__ import annotations

import numpy as np
import pytest

import d2f.sim
from d2f import pusht
from d2f.pusht.dynamics import HeuristicModel
from d2f.pusht.eval import run_episode
from d2f.pusht.track import PushTracker


def test_tracking_follows_the_t_through_pushes():
    shape = pusht.TShape.from_scene("push_t")
    world = d2f.sim.World.from_scene("push_t", seed=5)
    body = shape.surface_points(0.01)  # the top face in the block frame

    def truth():
        T = np.asarray(world.body_pose("tblock"))
        return body @ T[:3, :3].T + T[:3, 3]

    xyz, start = truth(), pusht.pose2d(world.body_pose("tblock"))
    tracker = PushTracker(world)
    for k in range(3):
        push = pusht.Push.from_array(pusht.sample_pushes(shape, pusht.pose2d(world.body_pose("tblock")), 1, seed=k)[0])
        r = tracker.push(push, xyz)
        assert r.ok and r.inliers >= 0.5 * r.tracked > 0 and r.queried == len(body)
        xyz = r.xyz
    moved = np.linalg.norm(pusht.pose2d(world.body_pose("tblock"))[:2] - start[:2])
    err = np.linalg.norm(xyz - truth(), axis=1)
    assert moved > 0.03 and err.max() < 0.003, (moved, err.max())  # 3 pushes, errors added up: < 3 mm


def test_tracker_input_checks_and_lost_points():
    world = d2f.sim.World.from_scene("push_t", seed=0)
    with pytest.raises(ValueError, match="every"):
        PushTracker(world, every=0)
    far = np.array([[5.0, 5.0, 0.05]] * 10)  # nothing the camera sees on the T: no fit, points unchanged
    r = PushTracker(world).push(pusht.Push(0.3, 0.0, 1.0, 0.0, 0.02), far)
    assert not r.ok and r.queried == 0 and np.array_equal(r.xyz, far)


def test_push_hook_from_python_and_undo_on_error():
    world = d2f.sim.World.from_scene("push_t", seed=2)
    T = np.asarray(world.body_pose("tblock"))
    frames = []
    cam = world.camera("front")
    world.push(c_x=T[0, 3] - 0.2, c_y=T[1, 3], dir_x=1.0, dir_y=0.0, distance=0.1,
               on_step=lambda: frames.append(world.render(cam).rgb.copy()), every=8)
    assert len(frames) > 20 and not np.array_equal(frames[0], frames[-1])
    before = np.asarray(world.save_state().values).copy()

    def boom():
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        world.push(c_x=T[0, 3] - 0.2, c_y=T[1, 3], dir_x=1.0, dir_y=0.0, distance=0.1, on_step=boom)
    np.testing.assert_array_equal(np.asarray(world.save_state().values), before)
    with pytest.raises(ValueError, match="callable"):
        world.push(c_x=0.3, c_y=0.0, dir_x=1.0, dir_y=0.0, distance=0.1, on_step=3)


def test_tracked_episode():
    r = run_episode(HeuristicModel(), 3, 0, r=16, max_pushes=2, observation="tracked")
    assert r["observation"] == "tracked" and r["tracking_failures"] == 0 and 1 <= r["pushes"] <= 2

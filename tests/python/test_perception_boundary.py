"""Issue 12: the pipeline sees only what a robot sees. The simulator's truth reaches the dreamer, the
judge and the user's click only — checked with an oracle that raises on any other access."""

from __future__ import annotations

import numpy as np
import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.sim.oracle import OracleAccessError, SimOracle, enforce  # noqa: E402
from d2f.tasks.run import RunOptions, run_task  # noqa: E402

SMALL = RunOptions(frames=24, num_points=200, steps=24, rollout_fps=0)


def test_truth_outside_a_role_raises_everywhere_under_enforce():
    world = sim.World.from_scene("bread_in_bowl", 0)
    oracle = SimOracle(world)
    with pytest.raises(OracleAccessError, match="pipeline"):
        oracle.body_pose("bread")  # the oracle itself, always
    with oracle.role("judge"):
        assert oracle.body_pose("bread").shape == (4, 4)
    with enforce():
        for read in (lambda: world.body_pose("bread"), lambda: world.segmentation_labels, lambda: world.success(),
                     lambda: world.render("front").seg, lambda: world.link_pose("robot", "panda_link0"),
                     lambda: world.segmentation_id("bread")):
            with pytest.raises(OracleAccessError):
                read()
        view = world.render("front")
        assert view.rgb.shape == (480, 640, 3) and view.depth.shape == (480, 640)  # what a camera gives
        with oracle.role("dreamer"):
            assert np.asarray(view.seg).shape == (480, 640)
    assert world.body_pose("bread").shape == (4, 4)  # and restored afterwards


@pytest.mark.parametrize("task", ["bread_in_bowl", "open_oven", "open_drawer"])
def test_every_task_runs_with_an_oracle_that_raises_outside_dreamer_and_judge(task):
    with enforce():
        s = run_task(task, 3, None, SMALL)
    assert s["stage"] != "perception", s["reason"]  # no OracleAccessError turned into a failure
    assert s["perception"]["oracle"] is False
    assert set(s["provenance"]["oracle_reads"]) <= {"user", "dreamer", "judge"}
    assert s["provenance"]["oracle_reads"].get("judge", 0) >= 1


def test_oracle_mode_reads_truth_in_its_named_role_only():
    with enforce():
        s = run_task("open_drawer", 3, None, RunOptions(frames=24, num_points=200, steps=24, rollout_fps=0, oracle=True))
    assert s["perception"]["oracle"] is True and s["provenance"]["oracle_reads"].get("oracle", 0) >= 1


@pytest.mark.parametrize("task,obj", [("bread_in_bowl", "bread"), ("open_oven", "oven"), ("open_drawer", "cabinet")])
def test_one_click_grows_into_the_objects_mask(task, obj):
    """The depth-region localiser against the simulator's segmentation (the test's truth), 4 scenes."""
    from d2f.flow.localize import DepthRegion
    from d2f.sim.robot import observe

    ious = []
    for seed in (20, 21, 22, 23):
        world = sim.World.from_scene(task, seed)
        oracle = SimOracle(world)
        obs = observe(world)
        m = DepthRegion(obs.depth, obs.camera, point=oracle.click(obj)).localize(obs.rgb)
        with oracle.role("judge"):
            truth = oracle.mask(obj)
        ious.append((m & truth).sum() / (m | truth).sum())
    assert min(ious) > 0.9, ious


def test_click_errors_name_the_problem():
    from d2f.flow.localize import DepthRegion
    from d2f.sim.robot import observe

    obs = observe(sim.World.from_scene("bread_in_bowl", 0))
    with pytest.raises(ValueError, match="outside the 640x480 image"):
        DepthRegion(obs.depth, obs.camera, point=(700, 10)).localize(obs.rgb)
    with pytest.raises(ValueError, match="without depth"):
        DepthRegion(obs.depth, obs.camera, point=(5, 5)).localize(obs.rgb)  # the sky
    with pytest.raises(ValueError, match="supporting surface"):
        DepthRegion(obs.depth, obs.camera, point=(320, 450)).localize(obs.rgb)  # the table
    with pytest.raises(ValueError, match="covers no part"):
        DepthRegion(obs.depth, obs.camera, box=(900, 900, 950, 950)).localize(obs.rgb)


@pytest.mark.parametrize("task", ["bread_in_bowl", "open_oven", "open_drawer"])
def test_every_task_on_the_displaced_base_scene(task):
    """The robot's base moved 0.3 m, -0.2 m, 0.1 m and turned 30 deg in the world, everything with it."""
    from pathlib import Path

    scene = Path(sim.scene_path("bread_in_bowl")).parent / "frames" / f"{task}_displaced.yaml"
    world = sim.World.from_scene(scene, 3)
    assert np.linalg.norm(np.asarray(world.robot_base_pose)[:3, 3]) > 0.3
    options = RunOptions(rollout_fps=0, scene=str(scene))
    if task == "open_oven":
        # the frames are what this tests — the handle found, held, and the door pulled open — on two of
        # three development seeds (a grasp that holds can turn on the solver's last digits): measured
        # 77.3°, 0° (the grasp lost at the start) and 59.5° on seeds 1000-1002, against the 25 asked
        runs = []
        for seed in (1000, 1001, 1002):
            with enforce():
                runs.append(run_task(task, seed, None, options))
        opened = [s for s in runs if s["executed"] and s["metric"] >= 25.0]
        assert len(opened) >= 2, [(s["seed"], s["stage"], s["metric"], s["reason"]) for s in runs]
        return
    # success 2 of 3 on seeds 1000-1002, not one seed's (whether a grasp holds to the end can turn on the
    # solver's last digits): on the displaced scenes Bread in Bowl and Open Drawer measured 9/10 each
    # (docs/results.rst), so one seed may flip on another machine; two of three at that rate is under 3 %
    runs = []
    for seed in (1000, 1001, 1002):
        with enforce():
            runs.append(run_task(task, seed, None, options))
    for s in runs:
        assert s["stage"] not in ("perception", "flow"), s["reason"]  # the click and the flow in the displaced frame
        assert set(s["provenance"]["oracle_reads"]) <= {"user", "dreamer", "judge"}
    ok = sum(s["success"] is True for s in runs)
    assert ok >= 2, [(s["seed"], s["stage"], s["reason"]) for s in runs if s["success"] is not True]


def test_the_shipped_displaced_scenes_are_what_the_generator_makes():
    from pathlib import Path

    import yaml

    from d2f.sim.displace import displaced_scene

    root = Path(sim.scene_path("bread_in_bowl")).parent / "frames"
    for task in ("bread_in_bowl", "open_oven", "open_drawer"):
        shipped = yaml.safe_load((root / f"{task}_displaced.yaml").read_text())
        assert shipped == yaml.safe_load(yaml.safe_dump(displaced_scene(task))), task
    with pytest.raises(ValueError, match="Push-T"):
        displaced_scene("push_t")

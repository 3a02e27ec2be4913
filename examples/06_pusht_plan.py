"""Push-T: random-shooting pushes that follow the T's 3D object flow (paper Sec. III-C).

The T's flow extracted by d2f.flow from the Push-T dream (the T sliding and rotating to the goal),
scene particles from the four cameras (the T segmented from their RGB-D, no simulator labels), the
T's pose registered to its points, pushes sampled to make contact, each model's predicted cost of
its best push, then one trial with the shipped particle-model checkpoint (rendered observation: the
T's pose registered after every push; the loop stops on that estimate, then the simulator judges).
Prints what happened, writes nothing.
"""

import numpy as np

import d2f.sim
from d2f import pusht
from d2f.pusht.dream import dreamed_flow
from d2f.pusht.dynamics import HeuristicModel
from d2f.pusht.eval import run_episode
from d2f.pusht.observe import estimate_pose, t_points
from d2f.pusht.planner import plan_push
from d2f.pusht.dynamics import load_model

STATE = 1
world = d2f.sim.World.from_scene("push_t", seed=STATE)
shape = pusht.TShape.from_scene("push_t")
particles = pusht.observe_particles(world, shape, seed=0)
print(f"{len(particles)} scene particles (1.5 cm voxels), {particles.object.sum()} on the T; "
      f"features {particles.features(pusht.Push(0.4, 0, 1, 0, 0.05)).shape}")

flow = dreamed_flow(STATE)
keep = flow.visible[0]
points, visible = flow.points[:, keep], flow.visible[:, keep]
print(f"dreamed flow: {flow.num_frames} frames, {keep.sum()} points at frame 0, "
      f"{visible[-1].mean():.0%} of them still tracked at the end")

T0 = pusht.pose_from_2d(estimate_pose(t_points(world, shape), shape))  # registered, not read from the simulator
xyz = points[0]
body = (xyz - T0[:3, 3]) @ T0[:3, :3]  # the flow's points in the T's frame
for model in (HeuristicModel(), load_model("pose"), load_model("particle")):
    if hasattr(model, "track"):
        model.track(body)
    if hasattr(model, "observe"):
        model.observe(particles)
    step = plan_push(model, xyz, points, visible, shape, body_points=body, r=64, seed=0)
    print(f"{model.name:9s}: t* = {step.t_star}, subgoal frame {step.subgoal}, best predicted cost "
          f"{100 * step.cost:.2f} cm of {len(step.costs)} pushes")

result = run_episode(load_model("particle"), initial_state=STATE, seed=0, r=64, max_pushes=15, dreamed=flow)
print(f"particle model trial ({result['observation']} observation, {result['flow']} flow, "
      f"{'oracle' if result['perception']['oracle'] else 'non-oracle'} perception): stopped on {result['stop']}; "
      f"the judge: {'success' if result['success'] else 'fail'} after {result['pushes']} pushes, "
      f"{100 * result['position_error']:.1f} cm and {np.degrees(result['angle_error']):.1f} deg from the goal")

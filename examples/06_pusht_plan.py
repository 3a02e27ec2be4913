"""Push-T: random-shooting pushes that follow the T's 3D object flow (paper Sec. III-C).

Scene particles from the four cameras, pushes sampled to make contact, each model's predicted cost of
its best push, then one trial with the shipped particle-model checkpoint (privileged sim-state
observation and a scripted sim-state flow; see d2f.pusht.eval). Prints what happened, writes nothing.
"""

import numpy as np

import d2f.sim
from d2f import pusht
from d2f.pusht.dynamics import HeuristicModel
from d2f.pusht.eval import run_episode, scripted_flow
from d2f.pusht.planner import plan_push
from d2f.pusht_cli import load_model

world = d2f.sim.World.from_scene("push_t", seed=1)
shape = pusht.TShape.from_scene("push_t")
particles = pusht.observe_particles(world, shape, seed=0)
print(f"{len(particles)} scene particles (1.5 cm voxels), {particles.object.sum()} on the T; "
      f"features {particles.features(pusht.Push(0.4, 0, 1, 0, 0.05)).shape}")

T0 = world.body_pose("tblock")
body = (particles.xyz[particles.object] - T0[:3, 3]) @ T0[:3, :3]  # the T's particles in its frame
flow, visible = scripted_flow(body, pusht.pose2d(T0), shape.goal)
xyz = particles.xyz[particles.object]
for model in (HeuristicModel(), load_model("pose"), load_model("particle")):
    if hasattr(model, "track"):
        model.track(body)
    if hasattr(model, "observe"):
        model.observe(particles)
    step = plan_push(model, xyz, flow, visible, shape, body_points=body, r=64, seed=0)
    print(f"{model.name:9s}: t* = {step.t_star}, subgoal frame {step.subgoal}, best predicted cost "
          f"{100 * step.cost:.2f} cm of {len(step.costs)} pushes")

result = run_episode(load_model("particle"), initial_state=1, seed=0, r=64, max_pushes=15)
print(f"particle model trial: {'success' if result['success'] else 'fail'} after {result['pushes']} pushes, "
      f"{100 * result['position_error']:.1f} cm and {np.degrees(result['angle_error']):.1f} deg from the goal")

"""Bullet simulation: push the T-block, then grasp the bread with the Franka and lift it.

Physical throughout: the pusher and the fingers act through contacts and friction. Prints what
happened and writes nothing.
"""

import numpy as np

import d2f
import d2f.sim

# --- Push-T: push the block's stem end along its axis, then look at it from the top camera.
world = d2f.sim.World.from_scene("push_t", seed=3)
T = world.body_pose("tblock")
axis = T[:2, 0]                                    # the stem points along the block's -x
start = T[:2, 3] - (0.15 + 0.012 + 0.02) * axis    # 2 cm behind the stem's end
before = T[:2, 3].copy()
result = world.push(c_x=start[0], c_y=start[1], dir_x=axis[0], dir_y=axis[1], distance=0.1)
world.step(60)
moved = world.body_pose("tblock")[:2, 3] - before
print(f"push: {result.status.name}, block moved {100 * moved @ axis:.1f} cm along the push")
view = world.render("top")
tblock = view.seg == world.segmentation_id("tblock")
print(f"top camera: T-block covers {tblock.sum()} pixels, depth {view.depth[tblock].min():.3f}-{view.depth[tblock].max():.3f} m")
print(world.success())

# --- Put Bread in Bowl: a top-down grasp planned with the kinematic model's IK.
world = d2f.sim.World.from_scene("bread_in_bowl", seed=2)
panda = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
bread = world.body_pose("bread")
y = bread[:3, 1]
R = np.column_stack([np.cross(y, [0, 0, -1]), y, [0, 0, -1]])


def ik(p, seed):
    target = np.eye(4)
    target[:3, :3], target[:3, 3] = R, p
    r = panda.ik(target, seed)
    assert r.success, r
    return r.q


grasp = bread[:3, 3] + [0, 0, 0.022]
above = ik(grasp + [0, 0, 0.12], world.robot_q)
world.follow_trajectory(np.array([0.0, 2.0]), np.stack([world.robot_q, above]))
line = [ik(grasp + [0, 0, 0.12 * (1 - s)], above) for s in np.linspace(0, 1, 6)]
world.follow_trajectory(np.linspace(0, 1.2, 6), np.stack(line))
print(f"gripper closed on the bread at {100 * world.gripper_close(force=40.0).width:.1f} cm")
lift = [ik(grasp + [0, 0, 0.1 * s], line[-1]) for s in np.linspace(0, 1, 6)]
world.follow_trajectory(np.linspace(0, 1.2, 6), np.stack(lift))
print(f"bread lifted {100 * (world.body_pose('bread')[2, 3] - bread[2, 3]):.1f} cm by friction alone")

# Made by `d2f scene displace bread_in_bowl` (d2f.sim.displace): the scene with the robot's base and
# everything else moved by one rigid transform, so the world frame and the robot's base frame differ.
name: bread_in_bowl_displaced
physics: {solver_iterations: 80}
robot:
  model: franka_panda
  q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.7853981633974483]
  gripper_width: 0.08
  base_pose:
    xyz: [0.3, -0.2, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
bodies:
- name: table
  static: true
  shapes:
  - type: box
    size: [1.2, 1.4, 0.05]
    pose:
      xyz: [0.45, 0, -0.025]
  material:
    friction: 0.6
    pattern: wood
    color: [0.76, 0.6, 0.42]
    color2: [0.6, 0.45, 0.3]
    texture_scale: 0.02
  pose:
    xyz: [0.3, -0.2, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
- name: bread
  mass: 0.06
  shapes:
  - type: box
    size: [0.09, 0.05, 0.035]
    pose:
      xyz: [0, 0, 0.0175]
  - type: cylinder
    radius: 0.025
    length: 0.09
    pose:
      xyz: [0, 0, 0.035]
      rpy: [0, 1.5707963, 0]
  material:
    friction: 0.9
    pattern: noise
    color: [0.85, 0.62, 0.3]
    color2: [0.6, 0.38, 0.15]
    texture_scale: 0.006
    texture_seed: 5
  pose:
    xyz: [0.658012702, 0.179903811, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
  random:
    x: [-0.06, 0.06]
    y: [-0.05, 0.05]
    yaw: [-0.6, 0.6]
- name: bowl
  mass: 0.3
  shapes:
  - {type: bowl, radius: 0.06, height: 0.05, thickness: 0.006, segments: 16, flare: 0.35}
  material:
    friction: 0.7
    pattern: noise
    color: [0.2, 0.65, 0.25]
    color2: [0.1, 0.45, 0.15]
    texture_scale: 0.01
  pose:
    xyz: [0.808012702, -0.079903811, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
  random:
    x: [-0.06, 0.06]
    y: [-0.05, 0.05]
cameras:
- name: front
  width: 640
  height: 480
  fov_y: 0.9
  look_at:
    eye: [1.3, 0.0, 0.7]
    target: [0.5, 0, 0.05]
task: {type: bread_in_bowl, object: bread, container: bowl, container_radius: 0.075, container_height: 0.07}

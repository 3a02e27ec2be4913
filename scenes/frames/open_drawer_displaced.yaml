# Made by `d2f scene displace open_drawer` (d2f.sim.displace): the scene with the robot's base and
# everything else moved by one rigid transform, so the world frame and the robot's base frame differ.
name: open_drawer_displaced
physics: {solver_iterations: 80}
robot:
  model: franka_panda
  q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.7853981633974483]
  base_pose:
    xyz: [0.3, -0.2, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
bodies:
- name: table
  static: true
  shapes:
  - type: box
    size: [1.4, 1.6, 0.05]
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
articulations:
- name: cabinet
  fixed_base: true
  pose:
    xyz: [0.949519053, 0.175, 0.1]
    rpy: [0.0, -0.0, 0.523598776]
  random:
    x: [-0.03, 0.03]
    y: [-0.1, 0.1]
    yaw: [-0.2, 0.2]
  base:
    mass: 8.0
    shapes:
    - type: box
      size: [0.34, 0.36, 0.02]
      pose:
        xyz: [0, 0, 0.01]
    - type: box
      size: [0.34, 0.36, 0.02]
      pose:
        xyz: [0, 0, 0.19]
    - type: box
      size: [0.02, 0.36, 0.2]
      pose:
        xyz: [0.16, 0, 0.1]
    - type: box
      size: [0.34, 0.02, 0.2]
      pose:
        xyz: [0, 0.17, 0.1]
    - type: box
      size: [0.34, 0.02, 0.2]
      pose:
        xyz: [0, -0.17, 0.1]
    material:
      friction: 0.5
      pattern: wood
      color: [0.55, 0.35, 0.2]
      color2: [0.4, 0.25, 0.12]
      texture_scale: 0.015
  links:
  - name: drawer
    joint:
      type: prismatic
      axis: [-1, 0, 0]
      origin:
        xyz: [0, 0, 0.025]
      lower: 0.0
      upper: 0.25
      damping: 2.0
      friction: 0.5
      initial: [0.05, 0.1]
    mass: 0.8
    shapes:
    - type: box
      size: [0.3, 0.31, 0.01]
      pose:
        xyz: [0, 0, 0.005]
    - type: box
      size: [0.02, 0.33, 0.15]
      pose:
        xyz: [-0.16, 0, 0.075]
    - type: box
      size: [0.01, 0.31, 0.12]
      pose:
        xyz: [0.145, 0, 0.06]
    - type: box
      size: [0.3, 0.01, 0.12]
      pose:
        xyz: [0, 0.15, 0.06]
    - type: box
      size: [0.3, 0.01, 0.12]
      pose:
        xyz: [0, -0.15, 0.06]
    - type: box
      size: [0.02, 0.12, 0.02]
      pose:
        xyz: [-0.22, 0, 0.13]
    - type: box
      size: [0.05, 0.015, 0.02]
      pose:
        xyz: [-0.195, 0.05, 0.13]
    - type: box
      size: [0.05, 0.015, 0.02]
      pose:
        xyz: [-0.195, -0.05, 0.13]
    material:
      friction: 0.6
      pattern: checker
      color: [0.8, 0.75, 0.6]
      color2: [0.6, 0.5, 0.35]
      texture_scale: 0.02
cameras:
- name: front
  width: 640
  height: 480
  fov_y: 0.9
  look_at:
    eye: [0.2, 0.7, 0.6]
    target: [0.65, 0, 0.1]
task: {type: open_drawer, object: cabinet, joint: drawer}

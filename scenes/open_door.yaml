# Open Door (paper, Experiments "Tasks", after Robosuite's Door): a door in a frame on the table at a
# random position and yaw; the lever handle must be turned (latch) before the hinge moves; success
# when the door is opened >= 17 deg. The door faces -x (towards the robot); it opens towards the robot.
name: open_door
physics: {solver_iterations: 80}
robot:
  model: franka_panda
  q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.7853981633974483]
bodies:
  - name: table
    static: true
    shapes: [{type: box, size: [1.4, 1.6, 0.05], pose: {xyz: [0.45, 0, -0.025]}}]
    material: {friction: 0.6, pattern: wood, color: [0.76, 0.6, 0.42], color2: [0.6, 0.45, 0.3], texture_scale: 0.02}
articulations:
  - name: door
    fixed_base: true
    pose: {xyz: [0.7, 0, 0]}
    random: {x: [-0.05, 0.05], y: [-0.1, 0.1], yaw: [-0.25, 0.25]}
    base:            # frame: two posts and a lintel; opening 0.30 wide, 0.40 high
      mass: 10.0
      shapes:
        - {type: box, size: [0.04, 0.04, 0.44], pose: {xyz: [0, 0.17, 0.22]}}
        - {type: box, size: [0.04, 0.04, 0.44], pose: {xyz: [0, -0.17, 0.22]}}
        - {type: box, size: [0.04, 0.38, 0.04], pose: {xyz: [0, 0, 0.42]}}
      material: {friction: 0.5, pattern: wood, color: [0.45, 0.3, 0.2], color2: [0.3, 0.2, 0.12], texture_scale: 0.015}
    links:
      - name: hinge    # vertical hinge at the +y post; opening = positive rotation about -z (swings towards -x)
        joint: {type: revolute, axis: [0, 0, -1], origin: {xyz: [-0.02, 0.148, 0.01]}, lower: 0.0, upper: 1.6, damping: 0.3, friction: 0.05, latch: {joint: handle, threshold: 0.35, torque: 20.0}}
        mass: 1.5
        shapes: [{type: box, size: [0.02, 0.294, 0.39], pose: {xyz: [0.01, -0.147, 0.195]}}]
        material: {friction: 0.5, pattern: noise, color: [0.8, 0.78, 0.7], color2: [0.55, 0.5, 0.4], texture_scale: 0.01}
      - name: handle   # lever on the door's -x face pointing +y; pressing it down (positive about -x) releases the latch
        parent: hinge
        joint: {type: revolute, axis: [-1, 0, 0], origin: {xyz: [-0.03, -0.25, 0.2]}, lower: 0.0, upper: 0.8, damping: 0.01, spring_stiffness: 0.6, spring_rest: -0.2}   # preloaded shut
        mass: 0.1
        shapes:
          - {type: cylinder, radius: 0.008, length: 0.03, pose: {xyz: [0.015, 0, 0], rpy: [0, 1.5707963, 0]}}
          - {type: box, size: [0.015, 0.09, 0.015], pose: {xyz: [-0.005, 0.045, 0]}}
        material: {friction: 0.8, pattern: solid, color: [0.75, 0.7, 0.2]}
cameras:
  - {name: front, width: 640, height: 480, fov_y: 0.9, look_at: {eye: [0.2, -0.7, 0.6], target: [0.68, 0, 0.2]}}
task: {type: open_door, object: door, joint: hinge}

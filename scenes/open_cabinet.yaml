# Open Cabinet (issue 28, "Doors the robot opens itself"): a cupboard with a side-hinged door on the
# table, placed on a semicircular arc around the robot like the Open Oven's toaster oven and facing its
# base; the door hangs on a vertical hinge at its -y front edge and swings open towards the robot;
# success when it is opened >= 60 deg (the paper's oven threshold, Experiments "Tasks").
# Authored facing -x (towards the robot when the arc angle is 0).
name: open_cabinet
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
  - name: cupboard
    fixed_base: true
    pose: {xyz: [0.7, 0, 0]}
    random: {arc: {center: [0, 0], radius: [0.68, 0.75], angle: [-0.4, 0.4]}, yaw: [-0.1, 0.1]}
    base:            # a 0.28 deep x 0.30 wide x 0.32 high box open at the front (-x), a shelf half-way up
      mass: 5.0
      shapes:
        - {type: box, size: [0.28, 0.30, 0.02], pose: {xyz: [0, 0, 0.01]}}
        - {type: box, size: [0.28, 0.30, 0.02], pose: {xyz: [0, 0, 0.31]}}
        - {type: box, size: [0.02, 0.30, 0.32], pose: {xyz: [0.13, 0, 0.16]}}
        - {type: box, size: [0.28, 0.02, 0.32], pose: {xyz: [0, 0.14, 0.16]}}
        - {type: box, size: [0.28, 0.02, 0.32], pose: {xyz: [0, -0.14, 0.16]}}
        - {type: box, size: [0.25, 0.26, 0.015], pose: {xyz: [0.005, 0, 0.16]}}   # shelf
      material: {friction: 0.5, pattern: wood, color: [0.42, 0.3, 0.22], color2: [0.3, 0.2, 0.14], texture_scale: 0.015}
    links:
      # vertical hinge on the -y front edge (1 cm above the table); opening = positive rotation about +z
      # (the free edge swings towards -x, the robot). No gravity torque about a vertical hinge, so the
      # hinge's Coulomb friction alone holds the door where it is left, like the oven's balanced door:
      # 0.15 N·m, a pull of about 0.55 N at the handle (0.27 m from the hinge) moves it, no spring.
      # The range stops at 1.6 rad (92 deg), as the oven's; nothing else is in the door's way.
      - name: door
        joint: {type: revolute, axis: [0, 0, 1], origin: {xyz: [-0.14, -0.15, 0.01]}, lower: 0.0, upper: 1.6, damping: 0.05, friction: 0.15}
        mass: 0.5
        shapes:
          - {type: box, size: [0.012, 0.30, 0.30], pose: {xyz: [-0.006, 0.15, 0.15]}}
          - {type: box, size: [0.02, 0.015, 0.16], pose: {xyz: [-0.062, 0.265, 0.15]}}    # handle bar, vertical, 5 cm out (room for a finger)
          - {type: box, size: [0.05, 0.015, 0.015], pose: {xyz: [-0.037, 0.265, 0.22]}}   # handle posts
          - {type: box, size: [0.05, 0.015, 0.015], pose: {xyz: [-0.037, 0.265, 0.08]}}
        material: {friction: 0.6, pattern: noise, color: [0.78, 0.7, 0.55], color2: [0.5, 0.4, 0.28], texture_scale: 0.012}
cameras:
  # from the robot's right and above: the door's front and handle in view, closed and swung open towards -y
  - {name: front, width: 640, height: 480, fov_y: 0.9, look_at: {eye: [0.05, -0.6, 0.6], target: [0.55, 0, 0.14]}}
task: {type: open_cabinet, object: cupboard, joint: door}

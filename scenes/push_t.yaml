# Push-T (paper, Experiments "Tasks"): a T-block placed with a random position and yaw on a wooden
# platform; success when it is within 2 cm and 15 deg of the goal, the centre of the board facing
# forwards. Pushes are made by a cylindrical pusher at table height (paper Sec. III-C push skill).
name: push_t
physics: {timestep: 0.004166666666666667, solver_iterations: 20}
bodies:
  - name: table
    static: true
    shapes: [{type: box, size: [1.2, 1.2, 0.05], pose: {xyz: [0.5, 0, -0.025]}}]
    material: {friction: 0.5, pattern: noise, color: [0.45, 0.45, 0.48], color2: [0.3, 0.3, 0.32], texture_scale: 0.05}
  - name: platform          # the wooden board, 2 cm thick, top at z = 0.02
    static: true
    shapes: [{type: box, size: [0.5, 0.5, 0.02], pose: {xyz: [0.55, 0, 0.01]}}]
    material: {friction: 0.5, pattern: wood, color: [0.72, 0.52, 0.32], color2: [0.55, 0.36, 0.2], texture_scale: 0.01}
  - name: tblock             # bar 0.20 x 0.05 on a 0.15 x 0.05 stem, 3 cm tall; frame at the bar-stem junction
    mass: 0.2
    shapes:
      - {type: box, size: [0.05, 0.20, 0.03], pose: {xyz: [0.025, 0, 0.015]}}
      - {type: box, size: [0.15, 0.05, 0.03], pose: {xyz: [-0.075, 0, 0.015]}}
    material: {friction: 0.4, pattern: checker, color: [0.85, 0.2, 0.15], color2: [0.95, 0.85, 0.75], texture_scale: 0.01, texture_seed: 3}
    pose: {xyz: [0.55, 0, 0.02]}
    random: {x: [-0.08, 0.08], y: [-0.08, 0.08], yaw: [-3.14159, 3.14159]}   # stays on the board
pusher: {radius: 0.012, length: 0.05, height: 0.025, speed: 0.15, material: {friction: 0.3, pattern: solid, color: [0.2, 0.4, 0.9]}}
cameras:
  - {name: front, width: 640, height: 480, fov_y: 0.8, look_at: {eye: [1.05, 0.0, 0.6], target: [0.55, 0, 0.02]}}
  - {name: top, width: 640, height: 480, fov_y: 0.8, look_at: {eye: [0.55, 0.0, 0.8], target: [0.55, 0, 0.02], up: [1, 0, 0]}}
  - {name: left, width: 640, height: 480, fov_y: 0.8, look_at: {eye: [0.55, 0.7, 0.6], target: [0.55, 0, 0.02]}}
  - {name: right, width: 640, height: 480, fov_y: 0.8, look_at: {eye: [0.55, -0.7, 0.6], target: [0.55, 0, 0.02]}}
task:
  type: push_t
  object: tblock
  goal: {xyz: [0.55, 0, 0.02]}    # centre of the board, bar away from the robot ("facing forwards")

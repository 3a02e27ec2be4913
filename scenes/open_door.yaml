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
  # The door after robosuite's Door task (robosuite/models/assets/objects/door_lock.xml, ARISE-Initiative/robosuite;
  # the Door env's DoorObject(friction=0.0, damping=0.1, lock=True) in environments/manipulation/door.py):
  # a 0.44 x 0.58 x 0.04 m panel hinged on a 0.6 m post 0.255 m from its centre, the lever's axis 0.175 m
  # from the centre towards the free edge and 0.025 m below it, a 0.15 x 0.03 x 0.04 m lever on a 0.025 m
  # shaft whose centre line stands 0.10 m off the panel's mid-plane (0.065 m clear of the face: room for a
  # hand or fingers behind it), pointing towards the hinge; hinge damping 0.1, no hinge friction; the lever's
  # friction 0.1 and spring 1 N m/rad. Deviations: the hinge opens to 1.6 rad (robosuite 0.4; the dream
  # opens the door "all the way"); the lever turns one way only, down, to 1.57 rad (robosuite +-1.57) and is
  # preloaded against its rest stop (its 0.3 kg would otherwise sag it); the latch is the hinge held until
  # the lever is turned past 0.35 rad (robosuite's is a latch geom behind the frame); frame posts only.
  - name: door
    fixed_base: true
    pose: {xyz: [0.7, 0, 0]}
    random: {x: [-0.05, 0.05], y: [-0.1, 0.1], yaw: [-0.25, 0.25]}
    base:            # the frame: two posts (robosuite: cylinders r 0.03, 0.6 m, 7.85 kg); the opening 0.45 wide
      mass: 7.85
      shapes:
        - {type: cylinder, radius: 0.03, length: 0.6, pose: {xyz: [0, 0.255, 0.3]}}
        - {type: cylinder, radius: 0.03, length: 0.6, pose: {xyz: [0, -0.255, 0.3]}}
      material: {friction: 0.5, pattern: wood, color: [0.45, 0.3, 0.2], color2: [0.3, 0.2, 0.12], texture_scale: 0.015}
    links:
      - name: hinge    # vertical hinge on the +y post's axis; opening = positive rotation about -z (swings towards -x)
        joint: {type: revolute, axis: [0, 0, -1], origin: {xyz: [0, 0.255, 0]}, lower: 0.0, upper: 1.6, damping: 0.1, friction: 0.0, latch: {joint: handle, threshold: 0.35, torque: 20.0}}
        mass: 2.43
        shapes: [{type: box, size: [0.04, 0.44, 0.58], pose: {xyz: [0, -0.255, 0.3]}}]
        material: {friction: 1.0, pattern: noise, color: [0.8, 0.78, 0.7], color2: [0.55, 0.5, 0.4], texture_scale: 0.01}
      - name: handle   # the lever on the door's -x face pointing +y; pressing it down (positive about -x) releases the latch
        parent: hinge
        joint: {type: revolute, axis: [-1, 0, 0], origin: {xyz: [0, -0.43, 0.275]}, lower: 0.0, upper: 1.57, friction: 0.1, spring_stiffness: 1.0, spring_rest: -0.3}   # preloaded shut
        mass: 0.3
        shapes:
          - {type: cylinder, radius: 0.025, length: 0.1875, pose: {xyz: [-0.03125, 0, 0], rpy: [0, 1.5707963, 0]}}   # the shaft
          - {type: box, size: [0.03, 0.15, 0.04], pose: {xyz: [-0.10, 0.075, 0]}}                                # the lever
        material: {friction: 1.0, pattern: solid, color: [0.75, 0.7, 0.2]}
cameras:
  - {name: front, width: 640, height: 480, fov_y: 0.9, look_at: {eye: [0.2, -0.7, 0.7], target: [0.68, 0, 0.28]}}
task: {type: open_door, object: door, joint: hinge}

# yaml-language-server: $schema=../schemas/robot.schema.json
kind: robot
name: romeo
description: SoftBank Robotics (Aldebaran) Romeo, 1.46 m, via example-robot-data.
example_robot_data:
  name: romeo
  urdf: romeo_description/urdf/romeo.urdf
  srdf: romeo_description/srdf/romeo.srdf
base_link: base_link
head_frame: HeadRollLink
hands:
  - name: left
    frame: l_gripper
    gripper: {joint: LHand, open: 0.0, closed: 0.8}
  - name: right
    frame: r_gripper
    gripper: {joint: RHand, open: 0.0, closed: 0.8}
feet:
  - {name: left, frame: l_sole, size: [0.20, 0.10]}
  - {name: right, frame: r_sole, size: [0.20, 0.10]}
cameras:
  - {name: left, frame: CameraLeft_frame, calibration: kbhumanoid/cameras/left.yaml,
     optical_offset: {xyz: [0, 0, 0], rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]}}
reference_posture:
  name: half_sitting
  srdf_state: half_sitting
# Stiffer shoulders: reaching the cup at the bar counter, the elbow otherwise
# drops onto it (the collision hint named the shoulder joints).
posture_weights: {"?Shoulder*": 3.0}
# The URDF gives the hands and fingers velocity="0"; the grasp moves the hands.
velocity_limits: {"?Hand": 1.0}
# Fingers and thumbs follow the hand joints (mimic) and the planner leaves them alone.
locked_joints: [LHand, RHand, "?Finger*", "?Thumb*"]

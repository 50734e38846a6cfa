# yaml-language-server: $schema=../schemas/robot.schema.json
#
# SoftBank Robotics' Romeo, from the example-robot-data package
# (pip install 'kbtool[robots]').  Written from the README and `kbtool validate`
# alone; nothing in kbtool's code knows about Romeo.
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
  # LHand/RHand close the three fingers and the thumb (the others mimic it):
  # 0 is a fist, 1 open.  l_gripper/r_gripper lie inside the palm with +x along
  # the fingers; the grasp_offset is the one `kbtool validate` derives from the
  # pads (its grasp-frame check): between the thumb and the fingers, +x out of
  # the palm, +y along the closing.
  - name: left
    frame: l_gripper
    grasp_offset: {xyz: [0.0025, 0.0041, -0.0064], rpy: [-0.1015, 0.4992, 1.1528]}
    gripper: {joint: LHand, open: 1.0, closed: 0.0}
    contacts: ["LFinger*", "LThumb*"]
  - name: right
    frame: r_gripper
    grasp_offset: {xyz: [0.0026, 0.0042, 0.0064], rpy: [0.1014, -0.4994, 1.1526]}
    gripper: {joint: RHand, open: 1.0, closed: 0.0}
    contacts: ["RFinger*", "RThumb*"]
feet:
  # l_sole/r_sole lie on the soles (+z up), under the ankles: the flat of the
  # sole (the ankle link's collision mesh within 6 mm of the floor) runs from
  # 7.3 cm behind the frame to 12.1 cm in front of it, 5.5 cm inwards and 7.0 cm
  # outwards.
  - {name: left, frame: l_sole, size: [0.19, 0.12], offset: {xyz: [0.024, 0.007, 0.0]}}
  - {name: right, frame: r_sole, size: [0.19, 0.12], offset: {xyz: [0.024, -0.007, 0.0]}}
cameras:
  # CameraLeft_frame is x forward, z up (body convention): turned to its optical frame.
  # Romeo's own calibration is not in example-robot-data; kbhumanoid's stands in.
  - {name: left, frame: CameraLeft_frame, calibration: kbhumanoid/cameras/left.yaml,
     optical_offset: {xyz: [0, 0, 0], rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]}}
reference_posture:
  # The SRDF's half-sitting; it gives no root height, so kbtool puts the soles
  # on the floor (a guessed base_height: 0.9 left them 58 mm above it).
  name: half_sitting
  srdf_state: half_sitting
# Stiffer shoulders: reaching the cup at the bar counter, the elbow otherwise
# drops onto it (the collision hint named the shoulder joints).
posture_weights: {"?Shoulder*": 3.0}
# The URDF gives the hands and fingers velocity="0"; the grasp moves the hands
# and the fingers and thumbs that mimic them.
velocity_limits: {"?Hand": 1.0, "?Finger*": 1.0, "?Thumb*": 1.0}
# Fingers and thumbs follow the hand joints (mimic) and the planner leaves them alone.
locked_joints: [LHand, RHand, "?Finger*", "?Thumb*"]

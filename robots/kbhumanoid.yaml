# yaml-language-server: $schema=../schemas/robot.schema.json
#
# kbtool's own HRP-2-class humanoid (see kbhumanoid/generate_urdf.py).
# A profile tells kbtool what it needs beyond the URDF: which frames are the
# hands, soles and head cameras, the reference posture, and which joints the
# planner must leave alone.  Adding another humanoid takes only a file like this.
kind: robot
name: kbhumanoid
description: HRP-2-class humanoid, 1.41 m, 60 kg, 34 joints (30 + 2 parallel-jaw grippers of 2), primitive geometry.
urdf: kbhumanoid/kbhumanoid.urdf
base_link: base_link
head_frame: head_link

hands:
  # A parallel-jaw gripper: two 8 cm fingers below the 8 cm palm slide apart
  # along y, 2 * (q + 5 mm) apart (2 mm to 11 cm).  The grasp frame sits
  # between the fingers, 4.2 cm below the palm (6.2 cm below the hand frame):
  # its x axis points out of the palm (the approach direction), its z axis
  # along the object axis the fingers close around, its y axis the closing
  # direction.  Handles are matched against it; the planner moves it further
  # out for objects wider than 8 cm and closes the fingers only until they
  # touch (plan.json's "grasps").
  - name: left
    frame: l_hand_link
    grasp_offset: {xyz: [0.0, 0.0, -0.062], rpy: [0.0, 1.5707963267948966, 0.0]}
    gripper: {joint: l_gripper, open: 0.05, closed: -0.004}
    contacts: [l_finger_link, l_finger2_link]
  - name: right
    frame: r_hand_link
    grasp_offset: {xyz: [0.0, 0.0, -0.062], rpy: [0.0, 1.5707963267948966, 0.0]}
    gripper: {joint: r_gripper, open: 0.05, closed: -0.004}
    contacts: [r_finger_link, r_finger2_link]

feet:
  # Sole frames lie on the sole, +z up; the rectangle is the support area.
  - {name: left, frame: l_sole, size: [0.22, 0.13], offset: {xyz: [0.02, 0.0, 0.0]}}
  - {name: right, frame: r_sole, size: [0.22, 0.13], offset: {xyz: [0.02, 0.0, 0.0]}}

cameras:
  # Optical frames (z forward, x right, y down), 7 cm apart.
  - {name: left, frame: left_camera_optical_frame, calibration: kbhumanoid/cameras/left.yaml}
  - {name: right, frame: right_camera_optical_frame, calibration: kbhumanoid/cameras/right.yaml}

reference_posture:
  name: half_sitting
  # Knees bent so the hips, knees and ankles keep the feet flat under the hips.
  base_height: 0.65263
  joints:
    l_hip_pitch: -0.4
    l_knee: 0.8
    l_ankle_pitch: -0.4
    r_hip_pitch: -0.4
    r_knee: 0.8
    r_ankle_pitch: -0.4
    l_shoulder_pitch: 0.17
    l_shoulder_roll: 0.25   # out from the chest: at 0.17 the upper arm grazed it holding the cup
    l_elbow: -0.52
    r_shoulder_pitch: 0.17
    r_shoulder_roll: -0.25
    r_elbow: -0.52
    l_gripper: 0.05
    r_gripper: 0.05

# The grippers (and their mimic fingers) are opened and closed by the
# planner's grasp phase, never by IK.
locked_joints: ["?_gripper", "?_gripper_mimic"]

# Stiffer shoulder rolls: pouring, the bottle's hand passes close to the cup's
# fingers and the left upper arm to the chest.
posture_weights: {"?_shoulder_roll": 3.0}

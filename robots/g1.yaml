# yaml-language-server: $schema=../schemas/robot.schema.json
#
# Unitree G1 (29 joints, three-finger hands), from the example-robot-data
# package (pip install 'kbtool[robots]').  Written from the README and
# `kbtool validate` alone; nothing in kbtool's code knows about G1.  The URDF
# has no SRDF and no sole frames.
kind: robot
name: g1
description: Unitree G1 (1.32 m, 29 joints + two 7-joint hands), via example-robot-data.
example_robot_data:
  name: g1
  urdf: g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf
base_link: pelvis
head_frame: torso_link
hands:
  # The palm links have +x along the fingers; the index and middle fingers
  # curl towards the thumb.  The finger joints have no mimic: the middle
  # finger's base joint stands for the gripper and the others follow it
  # (gripper.follow); the grasp_offset is the one `kbtool validate` derives
  # from the pads (its grasp-frame check): between the thumb and the fingers,
  # +x out of the palm, +y along the closing (diagonal to the palm).
  - name: left
    frame: left_hand_palm_link
    grasp_offset: {xyz: [0.0584, -0.0271, 0.0], rpy: [-3.1416, -0.0046, -0.9144]}
    gripper:
      joint: left_hand_middle_0_joint
      open: 0.0
      closed: -1.2
      follow: {left_hand_middle_1_joint: [0.0, -1.2], left_hand_index_0_joint: [0.0, -1.2],
               left_hand_index_1_joint: [0.0, -1.2], left_hand_thumb_1_joint: [0.0, 0.8],
               left_hand_thumb_2_joint: [0.0, 1.2]}
    contacts: ["left_hand_index_*", "left_hand_middle_*", "left_hand_thumb_[12]_link"]
  - name: right
    frame: right_hand_palm_link
    grasp_offset: {xyz: [0.0585, 0.0272, 0.0001], rpy: [0.0, 0.0085, 0.9144]}
    gripper:
      joint: right_hand_middle_0_joint
      open: 0.0
      closed: 1.2
      follow: {right_hand_middle_1_joint: [0.0, 1.2], right_hand_index_0_joint: [0.0, 1.2],
               right_hand_index_1_joint: [0.0, 1.2], right_hand_thumb_1_joint: [0.0, -0.8],
               right_hand_thumb_2_joint: [0.0, -1.2]}
    contacts: ["right_hand_index_*", "right_hand_middle_*", "right_hand_thumb_[12]_link"]
feet:
  # The ankle-roll links are 3.5 cm above the sole (the URDF's contact spheres
  # at z = -0.03, radius 5 mm, x from -0.05 to 0.12, y +-0.03).
  - {name: left, frame: left_ankle_roll_link, size: [0.18, 0.07], offset: {xyz: [0.035, 0.0, -0.035]}}
  - {name: right, frame: right_ankle_roll_link, size: [0.18, 0.07], offset: {xyz: [0.035, 0.0, -0.035]}}
cameras:
  # The RealSense D435 link is x forward, z up (tilted down): its optical frame is
  # turned.  G1's calibration is not in example-robot-data; kbhumanoid's stands in.
  - {name: rgb, frame: d435_link, calibration: kbhumanoid/cameras/left.yaml,
     optical_offset: {xyz: [0, 0, 0], rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]}}
reference_posture:
  # Knees bent; the arms held out and the elbows bent so the hands clear the
  # bar counter and the hips (validate and plan's collision hints named these
  # joints).  No base_height: kbtool puts the soles on the floor.
  name: half_sitting
  joints:
    left_hip_pitch_joint: -0.3
    left_knee_joint: 0.6
    left_ankle_pitch_joint: -0.3
    right_hip_pitch_joint: -0.3
    right_knee_joint: 0.6
    right_ankle_pitch_joint: -0.3
    left_shoulder_roll_joint: 0.4
    right_shoulder_roll_joint: -0.4
    left_elbow_joint: 1.3
    right_elbow_joint: 1.3
# The fingers: the planner never moves them (the grasp closes the middle finger).
locked_joints: ["*_hand_*"]

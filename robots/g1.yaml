# yaml-language-server: $schema=../schemas/robot.schema.json
kind: robot
name: g1
description: Unitree G1 (1.32 m, 29 joints + two 7-joint hands), via example-robot-data.
example_robot_data:
  name: g1
  urdf: g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf
base_link: pelvis
head_frame: torso_link
hands:
  - name: left
    frame: left_hand_palm_link
    grasp_offset: {xyz: [0.07, -0.03, 0.0], rpy: [0.0, 0.0, 0.0]}
    gripper: {joint: left_hand_middle_0_joint, open: 0.0, closed: -0.8}
  - name: right
    frame: right_hand_palm_link
    grasp_offset: {xyz: [0.07, 0.03, 0.0], rpy: [0.0, 0.0, 0.0]}
    gripper: {joint: right_hand_middle_0_joint, open: 0.0, closed: 0.8}
feet:
  - {name: left, frame: left_ankle_roll_link, size: [0.18, 0.07], offset: {xyz: [0.035, 0.0, -0.035]}}
  - {name: right, frame: right_ankle_roll_link, size: [0.18, 0.07], offset: {xyz: [0.035, 0.0, -0.035]}}
cameras:
  # The RealSense D435 link is x forward, z up (tilted down): its optical frame is turned.
  - {name: rgb, frame: d435_link, calibration: kbhumanoid/cameras/left.yaml,
     optical_offset: {xyz: [0, 0, 0], rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]}}
reference_posture:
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
locked_joints: ["*_hand_*"]

# yaml-language-server: $schema=../schemas/robot.schema.json
#
# PAL Robotics' Talos, from the example-robot-data package.  Install it with
#   pip install 'kbtool[robots]'
# Nothing in kbtool's code knows about Talos: this profile is all it takes.
kind: robot
name: talos
description: PAL Robotics Talos (1.75 m, 32 actuated joints and 2 x 6 mimic finger joints, talos_full_v2), via example-robot-data.
example_robot_data:
  name: talos
  urdf: talos_data/robots/talos_full_v2.urdf
  srdf: talos_data/srdf/talos.srdf
base_link: base_link
head_frame: head_2_link

hands:
  # Talos's gripper base link: its -z axis points out of the palm.  The full
  # model (talos_full_v2) is used because its finger joints mimic the gripper
  # joint (talos_reduced has them fixed open, so its gripper cannot close):
  # 0 is open (fingertips 9 cm apart), -1.0 closed.  The fingertips and the
  # inner phalanges are what may touch a grasped object.
  - name: left
    frame: gripper_left_base_link
    grasp_offset: {xyz: [0.0, 0.0, -0.12], rpy: [0.0, 1.5707963267948966, 0.0]}
    gripper: {joint: gripper_left_joint, open: 0.0, closed: -1.0}
    contacts: ["gripper_left_fingertip_*", "gripper_left_inner_*"]
  - name: right
    frame: gripper_right_base_link
    grasp_offset: {xyz: [0.0, 0.0, -0.12], rpy: [0.0, 1.5707963267948966, 0.0]}
    gripper: {joint: gripper_right_joint, open: 0.0, closed: -1.0}
    contacts: ["gripper_right_fingertip_*", "gripper_right_inner_*"]

feet:
  - {name: left, frame: left_sole_link, size: [0.20, 0.12]}
  - {name: right, frame: right_sole_link, size: [0.20, 0.12]}

cameras:
  # Talos has one RGB-D head camera (an Orbbec Astra).
  - {name: rgb, frame: rgbd_rgb_optical_frame, calibration: talos/cameras/rgbd_rgb.yaml}

reference_posture:
  name: half_sitting
  srdf_state: half_sitting
  # The SRDF's half-sitting with the arms held a little away from the body:
  # hanging as in the SRDF, the forearms brush the pelvis as soon as the torso
  # leans.
  joints:
    arm_left_2_joint: 0.35
    arm_right_2_joint: -0.35

# Talos' thighs are 1.2 cm apart in half-sitting: a stiffer posture task on the
# legs keeps them from swinging together while the upper body reaches.
posture_weights: {"leg_*": 3.0}

# The grippers and the finger joints that mimic them: the grasp phase moves them, never IK.
locked_joints: ["gripper_*"]

# In simulation (measured holding Talos's postures still in `kbtool simulate`):
# - its foot collision mesh is crowned by 2 mm underneath, so on a flat floor
#   it stands on its three lowest vertices, a 11 x 5 cm triangle inside the
#   20 x 12 cm sole: a flat box sole fitted to the mesh's bottom carries it as
#   the real, flat sole does;
# - at the default stiffness (20 x effort) a hip carrying the torso bent 36 deg
#   sags 0.02 rad and the robot tips over a 3.5 cm CoM margin; at 200 x effort
#   it sags 0.003 rad, as a stiff position-controlled joint does.
simulation: {soles: box}
servo: {kp_per_effort: 200.0}

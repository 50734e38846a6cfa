# yaml-language-server: $schema=../schemas/robot.schema.json
#
# IIT's iCub (1.04 m, 32 joints), from the example-robot-data package
# (pip install 'kbtool[robots]').  This URDF has rigid hands: no finger
# joints, so no gripper.  kbtool plans its walks and reaches, but refuses every
# grasp ("has no gripper"); `kbtool validate` warns of it (no-gripper).
kind: robot
name: icub
description: IIT iCub (1.04 m, 32 joints, rigid hands without finger joints), via example-robot-data.
example_robot_data:
  name: icub
  urdf: icub_description/robots/icub.urdf
  srdf: icub_description/srdf/icub.srdf
base_link: root_link
head_frame: head
hands:
  # l_gripper/r_gripper are the URDF's frames in the palm; no joint closes the hand.
  - {name: left, frame: l_gripper}
  - {name: right, frame: r_gripper}
feet:
  # l_sole/r_sole lie on the soles (+z up); iCub's feet are 12 cm x 5 cm.
  - {name: left, frame: l_sole, size: [0.12, 0.05]}
  - {name: right, frame: r_sole, size: [0.12, 0.05]}
reference_posture:
  # The SRDF's half-sitting.
  name: half_sitting
  srdf_state: half_sitting
  base_height: 0.59195   # the SRDF's root height left the soles 8 mm above the floor

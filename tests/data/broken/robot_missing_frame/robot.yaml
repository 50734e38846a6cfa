kind: robot
name: mini
urdf: robot.urdf
base_link: base_link
hands:
  - {name: left, frame: l_hand}
  - {name: right, frame: r_hand}
feet:
  - {name: left, frame: l_sole, size: [0.2, 0.1]}
locked_joints: [l_finger]

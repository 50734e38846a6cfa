# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# The bar counter the cup and bottle stand on.  Fixed: when the robot
# recognises it, it localises itself.  Its straight edges are extracted from
# the box automatically (segments: auto).
kind: object
name: bar_counter
description: A bar counter, 50 cm deep, 100 cm wide and 90 cm tall.
bop_id: 3
mobility: fixed

# Object frame on the floor under the centre; the robot works from the -x side.
shape:
  type: box
  size: [0.5, 1.0, 0.9]
  origin: {xyz: [0.0, 0.0, 0.45]}

appearance:
  color: [0.55, 0.38, 0.22]

supports:
  - name: top
    pose: {xyz: [0.0, 0.0, 0.9]}
    size: [0.5, 1.0]

spots:
  # 30 cm in front of the counter, facing it.
  - {name: front, xy: [-0.55, 0.0], yaw: 0.0}
  # A step farther back, 37 cm from it: room for a long arm to fold in front of
  # the body over the counter (the planner tries it when nothing plans from front).
  - {name: back, xy: [-0.62, 0.0], yaw: 0.0}

visual:
  shape: {enabled: false}
  color: {enabled: false}
  edges:
    enabled: true
    sigma: 6.0
    segments: auto
    feature_angle: 0.52

recognition:
  state: xy_yaw
  particles: 800
  iterations: 20
  confidence: {max_std_position: 0.02, max_std_rotation: 0.05}

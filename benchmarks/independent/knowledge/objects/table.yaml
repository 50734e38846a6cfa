# yaml-language-server: $schema=../../../../schemas/object.schema.json
#
# The table the benchmark's objects stand on: a textured box, fixed, with its
# top as the support surface and its straight top edges for self-localisation.
kind: object
name: table
description: A table, 1.0 m by 0.7 m, 0.75 m tall (MuJoCo box, speckled texture).
bop_id: 10
mobility: fixed

shape:
  type: box
  size: [1.0, 0.7, 0.75]
  origin: {xyz: [0.0, 0.0, 0.375]}

appearance:
  color: [0.62, 0.48, 0.33]

supports:
  - name: top
    pose: {xyz: [0.0, 0.0, 0.75]}
    size: [1.0, 0.7]

visual:
  # Its top and sides in the depth image pin down height, roll and pitch; its
  # straight top edges pin down x, y and yaw.
  shape: {enabled: true, sigma: 0.01, gate: 0.03}
  color: {enabled: false}
  edges:
    enabled: true
    sigma: 6.0
    segments: auto
    feature_angle: 0.52

recognition:
  # Fixed: self-localisation corrects the whole camera pose (x, y, z, roll,
  # pitch, yaw) within the spread of a prior a few centimetres and degrees off.
  state: 6dof
  particles: 800
  iterations: 20
  spread: {position: 0.05, rotation: 0.05}
  confidence: {max_std_position: 0.02, max_std_rotation: 0.05}

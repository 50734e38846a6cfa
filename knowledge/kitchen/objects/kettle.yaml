# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# A kettle (the paper's Fig. 2): a handle to hold it by and a manipulate frame
# at its spout, the red sphere of the paper's figure.
kind: object
name: kettle
description: A stainless kettle, 19 cm across and 20 cm tall.
bop_id: 5
mobility: movable

shape:
  type: mesh
  file: ../meshes/kettle.ply

appearance:
  color: [0.78, 0.78, 0.80]

# For physics simulation: an empty steel kettle (its closed mesh at the default
# density would weigh 2.1 kg).
mass: 0.9

handles:
  # The handle arches over the lid (the mesh's bar along y, 26 cm up, on two
  # posts 4 cm apart); grasp it from above (x down), the fingers closing round
  # the bar (z along y) from its front and back.  A rotation of up to 20
  # degrees about the bar is accepted.
  - name: top
    link: base
    pose: {xyz: [0.0, 0.0, 0.26], rpy: [-1.5707963267948966, 1.5707963267948966, 0.0]}
    hand: either
    constraint: {type: angle_range, axis: [0.0, 0.0, 1.0], min: -0.35, max: 0.35}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.08, retreat: 0.08}

manipulate:
  link: base
  pose: {xyz: [-0.12, 0.0, 0.15]}
  motions:
    - name: pour
      description: Tilt the kettle forward about its spout.
      keyframes:
        - {t: 0.0, pose: {xyz: [0.0, 0.0, 0.0]}}
        - {t: 1.5, pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, -0.8, 0.0]}}
        - {t: 3.0, pose: {xyz: [0.0, 0.0, 0.0]}}

visual:
  shape: {enabled: true, sigma: 0.01, gate: 0.03}
  color: {enabled: false}
  edges: {enabled: false}

recognition:
  state: xy_yaw
  particles: 500
  iterations: 15

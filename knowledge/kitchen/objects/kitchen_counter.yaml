# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# The kitchen counter with its sink (the paper's Fig. 6): fixed and textureless,
# so it is recognised from straight edges alone, and used for self-localisation.
kind: object
name: kitchen_counter
description: Kitchen counter, 65 cm deep, 160 cm wide, 85 cm tall, with a sink basin.
bop_id: 4
mobility: fixed

shape:
  type: mesh
  file: ../meshes/kitchen_counter.stl

appearance:
  color: [0.85, 0.85, 0.82]

supports:
  # The work top left of the sink, where the kettle stands.
  - name: top
    pose: {xyz: [0.0, -0.40, 0.85]}
    size: [0.6, 0.7]

spots:
  - {name: sink_front, xy: [-0.62, 0.30], yaw: 0.0, description: Facing the sink.}
  - {name: top_front, xy: [-0.62, -0.40], yaw: 0.0, description: Facing the work top.}

visual:
  shape: {enabled: false}
  color: {enabled: false}
  # The outer top edges, the basin rim and the basin floor are all straight
  # feature edges of the mesh, found automatically.
  edges:
    enabled: true
    sigma: 6.0
    segments: auto
    feature_angle: 0.52

recognition:
  state: xy_yaw
  particles: 1000
  iterations: 25
  spread: {position: 0.10, rotation: 0.15}
  confidence: {max_std_position: 0.02, max_std_rotation: 0.035}

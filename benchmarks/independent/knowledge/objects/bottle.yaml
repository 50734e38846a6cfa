# yaml-language-server: $schema=../../../../schemas/object.schema.json
#
# The silhouette distractor: a green bottle of the mug's radius (4.1 cm), 20 cm
# tall, modelled as a plain cylinder.
kind: object
name: bottle
description: A green bottle, 8.2 cm across and 20 cm tall.
bop_id: 12
mobility: movable

shape:
  type: cylinder
  radius: 0.041
  length: 0.20
  origin: {xyz: [0.0, 0.0, 0.10]}

appearance:
  color: [0.15, 0.55, 0.20]

visual:
  shape: {enabled: true, sigma: 0.006, gate: 0.03}
  color:
    enabled: true
    sigma: 0.18
    bins: {h: 16, s: 4, v: 1}
    achromatic: {enabled: true, s_min: 40, v_min: 20}
    conditions:
      - {name: normal, file: ../histograms/bottle.normal.yaml}
      - {name: dim, file: ../histograms/bottle.dim.yaml}
  edges: {enabled: false}

recognition:
  state: xy
  symmetry: {type: continuous, axis: [0.0, 0.0, 1.0]}
  particles: 1000
  iterations: 15
  spread: {position: 0.10, rotation: 0.3}
  confidence: {max_std_position: 0.015, max_std_rotation: 0.3, min_top_weight: 0.0001}

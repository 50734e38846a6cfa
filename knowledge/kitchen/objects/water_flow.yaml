# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# The water flow from the outlet (the paper's Fig. 9): a thin cylinder, found
# from 3D feature points alone (no colour, no straight edges).
kind: object
name: water_flow
description: The stream of water below the spout.
bop_id: 7
mobility: movable
# Water: seen and drawn, but hands and cups pass through it: the planner does not avoid
# it and a simulation gives it no body.
solid: false

shape:
  type: cylinder
  radius: 0.01
  length: 0.15
  origin: {xyz: [0.0, 0.0, -0.075]}   # the frame is at the top of the stream

visual:
  shape: {enabled: true, sigma: 0.008, gate: 0.03}
  color: {enabled: false}
  edges: {enabled: false}

recognition:
  state: xy
  symmetry: {type: continuous, axis: [0.0, 0.0, 1.0]}
  particles: 300
  iterations: 10
  spread: {position: 0.04, rotation: 0.1}

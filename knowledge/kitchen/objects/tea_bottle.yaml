# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# A 500 ml plastic tea bottle.  In shape alone it is easily taken for the cup
# (the paper's ambiguity), so its colour knowledge matters.
kind: object
name: tea_bottle
description: Plastic tea bottle with a green label, 7 cm across and 20 cm tall.
bop_id: 2
mobility: movable

# A surface of revolution, object frame at the centre of its base.
shape:
  type: mesh
  file: ../meshes/tea_bottle.obj

appearance:
  color: [0.15, 0.55, 0.20]

handles:
  - name: body
    link: base
    pose: {xyz: [0.0, 0.0, 0.08]}
    hand: either
    constraint: {type: free_axis, axis: [0.0, 0.0, 1.0]}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.10, retreat: 0.08}

# The manipulate frame is the bottle's mouth.  "pour" keeps the mouth nearly
# in place while tilting the bottle about the mouth's x axis, then rights it.
manipulate:
  link: base
  pose: {xyz: [0.0, 0.0, 0.205]}
  motions:
    - name: pour
      description: Tilt the bottle 100 degrees over the cup, hold, and bring it back.
      handles: [body]
      keyframes:
        - {t: 0.0, pose: {xyz: [0.0, 0.0, 0.0]}}
        - {t: 1.0, pose: {xyz: [0.0, 0.0, 0.03], rpy: [0.6, 0.0, 0.0]}}
        - {t: 2.0, pose: {xyz: [0.0, 0.0, 0.03], rpy: [1.2, 0.0, 0.0]}}
        - {t: 3.5, pose: {xyz: [0.0, 0.0, 0.03], rpy: [1.2, 0.0, 0.0]}}
        - {t: 4.5, pose: {xyz: [0.0, 0.0, 0.0]}}

visual:
  shape: {enabled: true, sigma: 0.006, gate: 0.03}
  color:
    enabled: true
    sigma: 0.18
    # Hue and saturation carry the colour; a single value bin keeps the cue
    # robust to brighter or darker light (HSV's point, as the paper notes).
    bins: {h: 16, s: 4, v: 1}
    achromatic: {enabled: true, s_min: 40, v_min: 20}
    conditions:
      - {name: normal, file: ../histograms/tea_bottle.normal.yaml}
      - {name: dim_warm, file: ../histograms/tea_bottle.dim_warm.yaml}
  edges: {enabled: false}

recognition:
  state: xy
  symmetry: {type: continuous, axis: [0.0, 0.0, 1.0]}
  particles: 1000
  iterations: 15
  spread: {position: 0.10, rotation: 0.3}
  confidence: {max_std_position: 0.015, max_std_rotation: 0.3, min_top_weight: 0.0001}

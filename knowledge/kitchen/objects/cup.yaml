# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# The cup of the paper's experiments (Okada et al. 2007, Fig. 5): modelled as an
# open cylinder (a cup: a 4 mm wall and a 6 mm bottom), recognised on the
# counter top in the xy plane from 3D feature points plus its colour histogram.
kind: object
name: cup
description: A red cup, 8 cm across and 10 cm tall, open at the top.
bop_id: 1
mobility: movable

# The object frame sits on the surface the cup rests on, at the centre of its
# base, +z up; so the cylinder's centre is half its height above it.  It is
# open at the top: a camera above the rim sees the inner wall and the inner
# bottom, which the shape cue then expects, not a lid.
shape:
  type: cylinder
  radius: 0.04
  length: 0.10
  wall: 0.004
  bottom: 0.006
  origin: {xyz: [0.0, 0.0, 0.05]}

appearance:
  color: [0.75, 0.12, 0.10]

# For physics simulation: an empty ceramic cup; its glaze grips like the default.
mass: 0.20
friction: 0.8

handles:
  # Grasp the body from any side, high up (3 cm under the rim) so that a hand
  # with a deep palm (Talos's reaches 5.7 cm below its grasp point) clears the
  # surface the cup stands on: the handle frame's z axis is the cup's axis and
  # the grasp may turn freely about it.  The hand approaches along the handle
  # frame's +x.
  - name: body
    link: base
    pose: {xyz: [0.0, 0.0, 0.07]}
    hand: either
    constraint: {type: free_axis, axis: [0.0, 0.0, 1.0]}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.10, retreat: 0.08}
  # Or from above, the fingers either side of the rim: the handle frame's x axis
  # points down the cup's axis, which is also the free axis.
  - name: rim
    link: base
    pose: {xyz: [0.0, 0.0, 0.10], rpy: [0.0, 1.5707963267948966, 0.0]}
    hand: either
    constraint: {type: free_axis, axis: [1.0, 0.0, 0.0]}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.10, retreat: 0.08}
  # Or the body from the front and above, the hand pitched 40 degrees down
  # (the fingers still close across the cup's 8 cm): for a tall robot whose
  # hand, coming level at a counter as high as its hips, would bring its thigh
  # to the counter (Talos).  The handle frame is pitched, so the cup's axis,
  # about which the grasp may turn, is tilted in it.
  - name: body_above
    link: base
    pose: {xyz: [0.0, 0.0, 0.07], rpy: [0.0, 0.6981317007977318, 0.0]}
    hand: either
    constraint: {type: free_axis, axis: [-0.6427876096865393, 0.0, 0.766044443118978]}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.10, retreat: 0.08}

# Named frames: the opening a pour aims at (rim centre, +z up out of the cup).
# As a container the cup can be a pour's target (tea_bottle pour).
frames:
  - name: mouth
    pose: {xyz: [0.0, 0.0, 0.10]}
    description: The centre of the rim; +z up out of the cup along its axis.
roles: [container]

# The manipulate frame is the rim centre: a "wash" moves it under the water.
manipulate:
  link: base
  pose: {xyz: [0.0, 0.0, 0.10]}
  motions:
    - name: wash
      description: Lift the cup, swirl it under the water flow, tip it to empty it, set it back.
      keyframes:
        - {t: 0.0, pose: {xyz: [0.0, 0.0, 0.0]}}
        - {t: 1.0, pose: {xyz: [0.02, 0.0, 0.03]}}
        - {t: 2.0, pose: {xyz: [-0.02, 0.0, 0.03]}}
        - {t: 3.0, pose: {xyz: [0.0, 0.0, 0.06], rpy: [-0.9, 0.0, 0.0]}}
        - {t: 4.0, pose: {xyz: [0.0, 0.0, 0.0]}}

visual:
  # 3D feature points must lie within 1 cm of the visible faces.
  shape: {enabled: true, sigma: 0.006, gate: 0.03}
  color:
    enabled: true
    sigma: 0.18
    # Hue and saturation carry the colour; a single value bin keeps the cue
    # robust to brighter or darker light (HSV's point, as the paper notes).
    bins: {h: 16, s: 4, v: 1}
    # White/black pixels (low saturation or value) go to their own two bins.
    achromatic: {enabled: true, s_min: 40, v_min: 20}
    conditions:
      - {name: normal, file: ../histograms/cup.normal.yaml}
      - {name: dim_warm, file: ../histograms/cup.dim_warm.yaml}
  # A plain cylinder has no straight edges worth matching.
  edges: {enabled: false}

recognition:
  state: xy            # the paper's experiment: position on the counter top
  symmetry: {type: continuous, axis: [0.0, 0.0, 1.0]}
  particles: 1000
  iterations: 15
  spread: {position: 0.10, rotation: 0.3}
  confidence: {max_std_position: 0.015, max_std_rotation: 0.3, min_top_weight: 0.0001}

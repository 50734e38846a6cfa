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

# For physics simulation: a full 500 ml PET bottle; PET is slipperier than glaze.
mass: 0.53
friction: 0.6

handles:
  # Held round its upper body, 13 cm up: held lower, pouring brings its
  # fingers against those of the hand holding the cup.
  - name: body
    link: base
    pose: {xyz: [0.0, 0.0, 0.13]}
    hand: either
    constraint: {type: free_axis, axis: [0.0, 0.0, 1.0]}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.10, retreat: 0.08}

# Named frames: the mouth the tea leaves by (the attention point a pour aims).
frames:
  - name: mouth
    pose: {xyz: [0.0, 0.0, 0.205]}
    description: The bottle's opening, +z out of it along the bottle's axis.

# The manipulate frame is the bottle's mouth.  "pour" is target-relative: its
# target is a container (default: the nearest; `plan ... --target cup`).  The
# key frames marked `frame: target` are in the container's `mouth` frame turned
# so its x axis points back towards the bottle: the planner lifts the bottle,
# brings it upright beside and above the opening, tips it about the target
# frame's y axis until its mouth is over the opening (1.2 rad, 69 deg; the
# body then reaches back towards +x, away from the cup), holds it there, rights
# it, and puts the bottle back where it stood.
manipulate:
  link: base
  pose: {xyz: [0.0, 0.0, 0.205]}
  motions:
    - name: pour
      description: Bring the bottle to the container, tilt it 69 degrees over the opening, hold, right it.
      handles: [body]
      target: {role: container, frame: mouth}
      keyframes:
        # upright, 12 cm back from the opening's centre and 14 cm above it:
        # its base clears the container's rim and the surface under it
        - {t: 1.0, frame: target, pose: {xyz: [0.12, 0.0, 0.14]}}
        - {t: 2.0, frame: target, pose: {xyz: [0.03, 0.0, 0.11], rpy: [0.0, -0.6, 0.0]}}
        # the mouth 8 cm over the opening's centre, tilted 1.2 rad (6 cm brought
        # the hand holding the bottle against the fingers holding the cup)
        - {t: 3.0, frame: target, pose: {xyz: [0.0, 0.0, 0.08], rpy: [0.0, -1.2, 0.0]}}
        - {t: 4.5, frame: target, pose: {xyz: [0.0, 0.0, 0.08], rpy: [0.0, -1.2, 0.0]}}
        - {t: 5.5, frame: target, pose: {xyz: [0.12, 0.0, 0.14]}}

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

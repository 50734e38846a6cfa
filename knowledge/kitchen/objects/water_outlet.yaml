# yaml-language-server: $schema=../../../schemas/object.schema.json
#
# The water outlet: an articulated URDF with a lever that opens the water.
kind: object
name: water_outlet
description: Single-lever mixer tap; lift the lever to open.
bop_id: 6
mobility: fixed

shape:
  type: urdf
  file: ../urdf/water_outlet.urdf
  configuration: {lever_joint: 0.0}

appearance:
  color: [0.80, 0.80, 0.85]

handles:
  # Pinch the lever's grip from the front, across its 2 cm width: the fingers
  # close along the lever's y, the palm lies flat (a palm closing on the 1.2 cm
  # thickness would stand up and hit the spout 4.4 cm below).
  - name: lever_grip
    link: lever
    pose: {xyz: [-0.10, 0.0, 0.006]}
    hand: right
    constraint: {type: rigid}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.06, retreat: 0.06}
  # From above, across the same 2 cm: for a hand whose palm, pinching from the
  # front, would reach down to the spout (Talos's is 10 cm tall).
  - name: lever_top
    link: lever
    pose: {xyz: [-0.10, 0.0, 0.006], rpy: [0.0, 1.5707963267948966, 0.0]}
    hand: right
    constraint: {type: rigid}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.06, retreat: 0.06}
  # From the front and above, the hand pitched 40 degrees down, across the same
  # 2 cm: the palm stays above the spout and the fingertips short of it, and the
  # wrist is 9 cm nearer the robot than from straight above (Talos reaches it
  # from the sink's front; from above its hand stops 27 cm short).  Backing off
  # 4 cm is enough to clear the open lever.
  - name: lever_slant
    link: lever
    pose: {xyz: [-0.10, 0.0, 0.006], rpy: [0.0, 0.6981317007977318, 0.0]}
    hand: right
    constraint: {type: rigid}
    approach: {direction: [1.0, 0.0, 0.0], pregrasp: 0.06, retreat: 0.04}

# The manipulate frame is the lever pivot.  Both motions drive the lever's
# own joint (URDF range [0, 0.7] rad): "open" lifts it to 0.5 rad, "close"
# pushes it back to 0 from wherever it is; the hand follows the lever's grip.
manipulate:
  link: column
  pose: {xyz: [0.0, 0.0, 0.25]}
  motions:
    - name: open
      description: Lift the lever to open the water.
      handles: [lever_grip, lever_top, lever_slant]
      keyframes:
        - {t: 0.0}
        - {t: 1.0, joints: {lever_joint: 0.25}}
        - {t: 2.0, joints: {lever_joint: 0.5}}
    - name: close
      description: Push the lever back down.
      handles: [lever_grip, lever_top, lever_slant]
      keyframes:
        - {t: 0.0}
        - {t: 1.5, joints: {lever_joint: 0.0}}

# Found from 3D feature points on its column and spout.
visual:
  shape: {enabled: true, sigma: 0.01, gate: 0.03}
  color: {enabled: false}
  edges: {enabled: false}

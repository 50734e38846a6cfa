# yaml-language-server: $schema=../../../../schemas/object.schema.json
#
# A mug with a handle: the mesh is pybullet_data's objects/mug.obj (pybullet
# 3.2.7 wheel on PyPI, zlib licence: meshes/mug.LICENSE.txt), unchanged.  Its
# frame is the centre of the base, +z up; the body is 8.2 cm across and 10 cm
# tall, the handle reaches to y = +8.1 cm.  The mesh is open (not watertight).
kind: object
name: mug
description: A red mug with a handle (pybullet_data's mug.obj).
bop_id: 11
mobility: movable

shape:
  type: mesh
  file: ../meshes/mug.obj

appearance:
  color: [0.75, 0.12, 0.10]

visual:
  # The same cue settings as the kitchen's cup: points within 3 cm of the
  # visible faces count, scored on a 6 mm scale.
  shape: {enabled: true, sigma: 0.006, gate: 0.03}
  # The colour histograms are learned by the benchmark from separate training
  # frames (MuJoCo's object masks), one condition per light.
  color:
    enabled: true
    sigma: 0.18
    bins: {h: 16, s: 4, v: 1}
    achromatic: {enabled: true, s_min: 40, v_min: 20}
    conditions:
      - {name: normal, file: ../histograms/mug.normal.yaml}
      - {name: dim, file: ../histograms/mug.dim.yaml}
  edges: {enabled: false}

recognition:
  state: xy            # position on the table; the handle's direction is not estimated
  particles: 1000
  iterations: 15
  spread: {position: 0.10, rotation: 0.3}
  confidence: {max_std_position: 0.015, max_std_rotation: 0.3, min_top_weight: 0.0001}

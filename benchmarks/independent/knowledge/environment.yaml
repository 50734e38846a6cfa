# yaml-language-server: $schema=../../../schemas/environment.schema.json
#
# The independent benchmark's scene (benchmarks/independent_scenes.py): a table
# with a handled mug and a green bottle of the same radius on it.  The scenes
# themselves are rendered by MuJoCo, not by kbtool; a red box (the colour
# distractor) stands on the table too but is not known to kbtool.
kind: environment
name: independent_table
description: MuJoCo-rendered table scene for kbtool's independent recognition benchmark.

spots:
  - {name: home, xy: [-0.9, 0.0], yaw: 0.0}

instances:
  # The table: 1.0 m x 0.7 m, its top 0.75 m above the floor, centred on the world origin.
  - name: table
    object: objects/table.yaml
    pose: {xyz: [0.0, 0.0, 0.0]}

  # Movable objects: nominal poses only; every frame places them anew.
  - name: mug
    object: objects/mug.yaml
    pose: {xyz: [0.0, 0.0, 0.75]}
    rests_on: table/top

  - name: bottle
    object: objects/bottle.yaml
    pose: {xyz: [0.1, 0.1, 0.75]}
    rests_on: table/top

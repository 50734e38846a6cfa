# yaml-language-server: $schema=../../schemas/environment.schema.json
#
# The paper's kitchen: a bar counter with a cup and a tea bottle on it, and a
# kitchen counter with a sink, a water outlet and a kettle.
#
# World frame (REP-103): on the floor, x forward from the robot's home, y to
# its left, z up.  All poses in metres and radians.
kind: environment
name: kitchen
description: Demonstration kitchen of Okada et al., IROS 2007.
world_frame: world

spots:
  # Where the robot starts, facing the two counters.
  - {name: home, xy: [0.0, 0.0], yaw: 0.0}

instances:
  - name: bar_counter
    object: objects/bar_counter.yaml
    pose: {xyz: [1.05, 0.80, 0.0]}

  - name: kitchen_counter
    object: objects/kitchen_counter.yaml
    pose: {xyz: [1.125, -0.90, 0.0]}

  # Movable objects: these poses are nominal; the world state holds the
  # current ones, written by `kbtool recognize --update`.
  - name: cup
    object: objects/cup.yaml
    pose: {xyz: [0.90, 0.72, 0.90]}
    rests_on: bar_counter/top

  - name: tea_bottle
    object: objects/tea_bottle.yaml
    pose: {xyz: [0.92, 0.92, 0.90]}
    rests_on: bar_counter/top

  - name: kettle
    object: objects/kettle.yaml
    pose: {xyz: [1.10, -1.35, 0.85]}
    rests_on: kitchen_counter/top

  # The outlet stands at the back of the sink, in the counter's frame.
  - name: water_outlet
    object: objects/water_outlet.yaml
    parent: {instance: kitchen_counter}
    pose: {xyz: [0.24, 0.30, 0.85]}

  # The water leaves the spout tip; its frame hangs from the outlet's link.
  - name: water_flow
    object: objects/water_flow.yaml
    parent: {instance: water_outlet, link: spout_tip}
    pose: {xyz: [0.0, 0.0, 0.0]}

world_state: state/world_state.yaml

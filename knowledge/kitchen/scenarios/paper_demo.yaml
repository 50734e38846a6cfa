# yaml-language-server: $schema=../../../schemas/scenario.schema.json
#
# The demonstration of Okada et al. (IROS 2007, section V), as far as kbtool
# plans it today: every step uses only knowledge (spots, handles, motions), and
# the steps marked with_vision first recognise their object in the images given
# to `kbtool plan --scenario ... --images SET`.
kind: scenario
name: paper_demo
description: Hold the cup and pour tea from the bottle, open the water, wash the cup, close the water.
environment: kitchen
steps:
  - name: pour_tea
    object: tea_bottle
    motion: pour
    with_vision: true
    hold: cup
    description: Grasp the cup and the plastic bottle, and pour tea into the cup.
  - name: open_water
    object: water_outlet
    motion: open
    description: At the sink, lift the outlet's lever.
  - name: wash_cup
    object: cup
    motion: wash
    with_vision: true
    description: Grasp the cup and wash it.
  - name: close_water
    object: water_outlet
    motion: close
    description: Push the lever back down.

# yaml-language-server: $schema=../../../schemas/scenario.schema.json
#
# The demonstration of Okada et al. (IROS 2007, section V-A):
#   1) grasp the cup and the plastic bottle, 2) pour the tea from the bottle
#   into the cup, 3) put both down, 4) grasp the cup and carry it to the sink,
#   5) open the water outlet and wash the cup.
# Every step uses only knowledge: spots, handles, support surfaces and motions.
# The steps marked with_vision first recognise their object in the images
# given to `kbtool plan --scenario ... --images SET`.  Each step starts from
# the object poses the previous steps left.
kind: scenario
name: paper_demo
description: Pour tea into the cup, put both down, carry the cup to the sink, wash it.
environment: kitchen
steps:
  # 1-3: one hand holds the cup where it stands while the other brings the
  # bottle to it and pours into its mouth (the motion's target); at the end the
  # bottle is put back and let go, then the cup.  With vision both the bottle
  # and the cup are recognised first.
  - name: pour_tea
    object: tea_bottle
    motion: pour
    target: cup
    with_vision: true
    hold: cup
    description: Grasp the cup and the plastic bottle, pour tea into the cup, put both down.

  # 4: pick the cup up at the bar counter, walk to the sink and put it on the
  # work top beside the basin.
  - name: carry_cup_to_sink
    object: cup
    with_vision: true
    place:
      surface: kitchen_counter/top
      xy: [-0.10, 0.30]
      spot: kitchen_counter/sink_front
    description: Grasp the cup and carry it to the sink.

  # 5: open the water, hold the cup under the stream and wash it, put it back.
  - name: open_water
    object: water_outlet
    motion: open
    description: At the sink, lift the outlet's lever.
  - name: wash_cup
    object: cup
    motion: wash
    spot: kitchen_counter/sink_front
    bring:
      relative_to: water_flow
      pose: {xyz: [0.0, 0.0, -0.20]}   # the cup's rim 10 cm under the spout
    place:
      surface: kitchen_counter/top
      xy: [-0.10, 0.30]
      spot: kitchen_counter/sink_front
    description: Hold the cup under the water flow, wash it, put it back on the work top.
  - name: close_water
    object: water_outlet
    motion: close
    description: Push the lever back down.

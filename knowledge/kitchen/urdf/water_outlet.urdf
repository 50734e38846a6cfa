<?xml version="1.0"?>
<!--
  A single-lever water outlet (mixer tap), mounted on the kitchen counter top.
  Object frame = outlet_base, on the counter surface, +z up, -x towards the
  robot.  Lifting the lever (lever_joint > 0) opens the water.  The spout
  reaches forward over the sink; spout_tip is where the water leaves it.
-->
<robot name="water_outlet">
  <material name="chrome"><color rgba="0.8 0.8 0.85 1"/></material>

  <link name="outlet_base">
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.06 0.06 0.03"/></geometry><material name="chrome"/></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.06 0.06 0.03"/></geometry></collision>
  </link>

  <joint name="column_fixed" type="fixed">
    <parent link="outlet_base"/><child link="column"/><origin xyz="0 0 0.03"/>
  </joint>
  <link name="column">
    <visual><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.015" length="0.24"/></geometry><material name="chrome"/></visual>
    <collision><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.015" length="0.24"/></geometry></collision>
  </link>

  <joint name="spout_fixed" type="fixed">
    <parent link="column"/><child link="spout"/><origin xyz="0 0 0.20"/>
  </joint>
  <link name="spout">
    <visual><origin xyz="-0.125 0 0"/><geometry><box size="0.25 0.025 0.025"/></geometry><material name="chrome"/></visual>
    <collision><origin xyz="-0.125 0 0"/><geometry><box size="0.25 0.025 0.025"/></geometry></collision>
  </link>

  <joint name="spout_tip_fixed" type="fixed">
    <parent link="spout"/><child link="spout_tip"/><origin xyz="-0.24 0 -0.0125"/>
  </joint>
  <link name="spout_tip"/>

  <!-- The lever pivots about y on top of the column; its grip points forward (-x).
       Its cartridge's viscous damping and dry friction (as physics simulation uses them)
       hold it where the hand leaves it. -->
  <joint name="lever_joint" type="revolute">
    <parent link="column"/><child link="lever"/><origin xyz="0 0 0.25"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.7" effort="5" velocity="2"/>
    <dynamics damping="0.05" friction="0.05"/>
  </joint>
  <link name="lever">
    <visual><origin xyz="-0.06 0 0.006"/><geometry><box size="0.12 0.02 0.012"/></geometry><material name="chrome"/></visual>
    <collision><origin xyz="-0.06 0 0.006"/><geometry><box size="0.12 0.02 0.012"/></geometry></collision>
  </link>
</robot>

<?xml version="1.0"?>
<robot name="mini">
  <link name="base_link"/>
  <link name="l_sole"/>
  <link name="l_hand"/>
  <joint name="l_leg" type="fixed"><parent link="base_link"/><child link="l_sole"/></joint>
  <joint name="l_arm" type="revolute"><parent link="base_link"/><child link="l_hand"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>

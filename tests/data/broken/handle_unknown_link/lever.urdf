<?xml version="1.0"?>
<robot name="lever">
  <link name="base"><collision><geometry><box size="0.05 0.05 0.02"/></geometry></collision></link>
  <link name="lever"><collision><geometry><box size="0.10 0.02 0.01"/></geometry></collision></link>
  <joint name="lever_joint" type="revolute">
    <parent link="base"/><child link="lever"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.7" effort="1" velocity="1"/>
  </joint>
</robot>

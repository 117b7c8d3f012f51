<?xml version="1.0"?>
<robot name="tiny">
  <link name="body">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 1.5707963267948966"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.005"/></inertial>
  </link>
  <link name="lower"/>
  <link name="toe"/>
  <link name="marker"/>
  <joint name="shoulder" type="revolute">
    <parent link="body"/><child link="upper"/>
    <origin xyz="0.2 0.1 -0.05" rpy="0.1 -0.2 0.3"/><axis xyz="0 2 0"/>
    <limit lower="-1.0" upper="0.5" effort="40" velocity="8"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="toe_fixed" type="fixed">
    <parent link="lower"/><child link="toe"/>
    <origin xyz="0 0.01 -0.2" rpy="0 0 0"/>
  </joint>
  <joint name="marker_fixed" type="fixed">
    <parent link="body"/><child link="marker"/>
    <origin xyz="0 0 0.1" rpy="0 0 -1.0"/>
  </joint>
  <joint name="selfloop" type="fixed">
    <parent link="marker"/><child link="marker"/>
  </joint>
  <joint name="zz_dangling" type="fixed">
    <parent link="body"/><child link="nowhere"/>
  </joint>
</robot>
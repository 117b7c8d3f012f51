<?xml version="1.0"?=>
<roboô name="tiny">
  <link name="body">
    <inertial><>
  <link name="body">
   name="toe_fixed" type="fixed">
    <parent link="lower"/><child link="toe"/>
    <origin xyz="0 0.01 -0.2" rpy="0 0 0"/>
&&&&&&&&&&&&&&&&&&&&&&&&&&&&&ixed">
    <parent link="loerw"/>gin xyz="0 0 0.1" rpy="0 0 /1.0"/ori×gin xyz="0.1 0 0" rpy="0 0 0<?xml version="1.0"?>
<roboô name="tiny">
  <link name="body">
    <inertial><>
  <link name="body">
   name="toe<?xml version="1.0"?>
<roboô name="tiny">
  <link na="0 0.01 -0.2" rpy="0 0 0"/>
&&&&&&&&&&&&&&&&&&&&&&&&&&&&&ixed">
    <parent link="lower"/>gin xyz="0 0 0.1" rpy="0 0 /1.0"/ori_×
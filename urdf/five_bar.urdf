<?xml version="1.0"?>
<!--
  A planar five-bar: two motors 0.2 m apart on the base (x axis), each with a 0.2 m
  proximal link and a 0.3 m distal link; the distal links meet at the tool point. The URDF is
  the spanning tree (the right distal link ends at right_tip); robots/five_bar.toml closes it
  with a loop closure of tip on right_tip. The distal joints keep one sign each (elbows out):
  the working mode, away from the serial singularities. Primitive geometry, no meshes.
-->
<robot name="five_bar">
  <link name="base_link">
    <visual><origin xyz="0 0 -0.02"/><geometry><box size="0.3 0.04 0.02"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="left_motor" type="revolute"><parent link="base_link"/><child link="left_proximal"/><origin xyz="-0.10000000000000001 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="left_proximal">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.01"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.015" length="0.02"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0"/><mass value="0.2"/><inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/></inertial>
  </link>
  <joint name="left_elbow" type="revolute"><parent link="left_proximal"/><child link="left_distal"/><origin xyz="0.20000000000000001 0 0.012" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="-0.1" effort="10" velocity="6"/></joint>
  <link name="left_distal">
    <visual><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.016 0.008"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.15 0 0"/><mass value="0.2"/><inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed"><parent link="left_distal"/><child link="tip"/><origin xyz="0.29999999999999999 0 0" rpy="0 0 0"/></joint>
  <link name="tip">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.012" length="0.03"/></geometry><material name="green"><color rgba="0.2 0.7 0.3 1"/></material></visual>
  </link>
  <joint name="right_motor" type="revolute"><parent link="base_link"/><child link="right_proximal"/><origin xyz="0.10000000000000001 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="right_proximal">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.01"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.015" length="0.02"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0"/><mass value="0.2"/><inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/></inertial>
  </link>
  <joint name="right_elbow" type="revolute"><parent link="right_proximal"/><child link="right_distal"/><origin xyz="0.20000000000000001 0 0.012" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0.1" upper="2.9" effort="10" velocity="6"/></joint>
  <link name="right_distal">
    <visual><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.016 0.008"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.15 0 0"/><mass value="0.2"/><inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/></inertial>
  </link>
  <joint name="right_tip_joint" type="fixed"><parent link="right_distal"/><child link="right_tip"/><origin xyz="0.29999999999999999 0 0" rpy="0 0 0"/></joint>
  <link name="right_tip">
  </link>
</robot>

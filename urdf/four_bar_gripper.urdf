<?xml version="1.0"?>
<!--
  A parallel-jaw gripper: each finger is the coupler of a parallelogram four-bar, a crank
  and a rocker of 0.06 m pivoting 0.03 m apart on the palm, so the finger translates as the crank
  turns. One motor drives the left crank; the right crank is its mimic. The URDF is the
  spanning tree: each finger hangs from its crank, each rocker is free, and
  robots/four_bar_gripper.toml closes the finger pivot on the rocker tip of each side.
  The fingers move in the x-z plane (joint axes along y). Primitive geometry, no meshes.
-->
<robot name="four_bar_gripper">
  <link name="palm">
    <visual><origin xyz="0 0 0.012"/><geometry><box size="0.14 0.04 0.02"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/></inertial>
  </link>
  <joint name="left_finger_crank_joint" type="revolute"><parent link="palm"/><child link="left_finger_crank"/><origin xyz="-0.014999999999999999 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.2" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="left_finger_crank">
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.008 0.012 0.06"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.02"/><inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/></inertial>
  </link>
  <joint name="left_finger_joint" type="revolute"><parent link="left_finger_crank"/><child link="left_finger"/><origin xyz="0 0 -0.059999999999999998" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="0.5" effort="10" velocity="6"/></joint>
  <link name="left_finger">
    <visual><origin xyz="-0.015 -0.01 0"/><geometry><box size="0.04 0.012 0.008"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <visual><origin xyz="0 -0.01 -0.025"/><geometry><box size="0.008 0.012 0.05"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.025"/><mass value="0.03"/><inertia ixx="3e-06" ixy="0" ixz="0" iyy="3e-06" iyz="0" izz="3e-06"/></inertial>
  </link>
  <joint name="left_finger_pivot_joint" type="fixed"><parent link="left_finger"/><child link="left_finger_pivot"/><origin xyz="-0.029999999999999999 0 0" rpy="0 0 0"/></joint>
  <link name="left_finger_pivot">
  </link>
  <joint name="left_fingertip_joint" type="fixed"><parent link="left_finger"/><child link="left_fingertip"/><origin xyz="0 0 -0.050000000000000003" rpy="0 0 0"/></joint>
  <link name="left_fingertip">
    <visual><origin xyz="0 -0.01 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.006" length="0.016"/></geometry><material name="green"><color rgba="0.2 0.7 0.3 1"/></material></visual>
  </link>
  <joint name="left_finger_rocker_joint" type="revolute"><parent link="palm"/><child link="left_finger_rocker"/><origin xyz="-0.044999999999999998 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="1.2" effort="10" velocity="6"/></joint>
  <link name="left_finger_rocker">
    <visual><origin xyz="0 0.012 -0.03"/><geometry><box size="0.008 0.012 0.06"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.02"/><inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/></inertial>
  </link>
  <joint name="left_finger_rocker_tip_joint" type="fixed"><parent link="left_finger_rocker"/><child link="left_finger_rocker_tip"/><origin xyz="0 0 -0.059999999999999998" rpy="0 0 0"/></joint>
  <link name="left_finger_rocker_tip">
  </link>
  <joint name="right_finger_crank_joint" type="revolute"><parent link="palm"/><child link="right_finger_crank"/><origin xyz="0.014999999999999999 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.2" upper="0.9" effort="10" velocity="6"/><mimic joint="left_finger_crank_joint" multiplier="1" offset="0"/></joint>
  <link name="right_finger_crank">
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.008 0.012 0.06"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.02"/><inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/></inertial>
  </link>
  <joint name="right_finger_joint" type="revolute"><parent link="right_finger_crank"/><child link="right_finger"/><origin xyz="0 0 -0.059999999999999998" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-1.2" upper="0.5" effort="10" velocity="6"/></joint>
  <link name="right_finger">
    <visual><origin xyz="0.015 -0.01 0"/><geometry><box size="0.04 0.012 0.008"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <visual><origin xyz="0 -0.01 -0.025"/><geometry><box size="0.008 0.012 0.05"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.025"/><mass value="0.03"/><inertia ixx="3e-06" ixy="0" ixz="0" iyy="3e-06" iyz="0" izz="3e-06"/></inertial>
  </link>
  <joint name="right_finger_pivot_joint" type="fixed"><parent link="right_finger"/><child link="right_finger_pivot"/><origin xyz="0.029999999999999999 0 0" rpy="0 0 0"/></joint>
  <link name="right_finger_pivot">
  </link>
  <joint name="right_fingertip_joint" type="fixed"><parent link="right_finger"/><child link="right_fingertip"/><origin xyz="0 0 -0.050000000000000003" rpy="0 0 0"/></joint>
  <link name="right_fingertip">
    <visual><origin xyz="0 -0.01 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.006" length="0.016"/></geometry><material name="green"><color rgba="0.2 0.7 0.3 1"/></material></visual>
  </link>
  <joint name="right_finger_rocker_joint" type="revolute"><parent link="palm"/><child link="right_finger_rocker"/><origin xyz="0.044999999999999998 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="-0.5" upper="1.2" effort="10" velocity="6"/></joint>
  <link name="right_finger_rocker">
    <visual><origin xyz="0 0.012 -0.03"/><geometry><box size="0.008 0.012 0.06"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.02"/><inertia ixx="2e-06" ixy="0" ixz="0" iyy="2e-06" iyz="0" izz="2e-06"/></inertial>
  </link>
  <joint name="right_finger_rocker_tip_joint" type="fixed"><parent link="right_finger_rocker"/><child link="right_finger_rocker_tip"/><origin xyz="0 0 -0.059999999999999998" rpy="0 0 0"/></joint>
  <link name="right_finger_rocker_tip">
  </link>
</robot>

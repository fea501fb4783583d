<?xml version="1.0"?>
<!-- A small test arm for mimic joints: three revolute arm joints, a wrist roll, and a
     two-finger gripper whose second finger and a further linkage joint mimic the first finger,
     pybullet-style (multiplier and offset). finger_right_joint = -1 * finger_left_joint;
     linkage_joint = 0.5 * finger_left_joint + 0.01. Primitive geometry only. -->
<robot name="mimic_gripper">
  <link name="base_link">
    <visual><geometry><cylinder radius="0.06" length="0.05"/></geometry></visual>
  </link>
  <link name="link1">
    <visual><origin xyz="0 0 0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry></visual>
  </link>
  <link name="link2">
    <visual><origin xyz="0 0 0.15"/><geometry><box size="0.04 0.04 0.3"/></geometry></visual>
  </link>
  <link name="link3">
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.035 0.035 0.2"/></geometry></visual>
  </link>
  <link name="wrist_link">
    <visual><geometry><cylinder radius="0.03" length="0.04"/></geometry></visual>
  </link>
  <link name="palm_link">
    <visual><geometry><box size="0.08 0.03 0.02"/></geometry></visual>
  </link>
  <link name="finger_left_link">
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></visual>
  </link>
  <link name="finger_right_link">
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></visual>
  </link>
  <link name="linkage_link">
    <visual><origin xyz="0 0 0.02"/><geometry><box size="0.008 0.008 0.04"/></geometry></visual>
  </link>
  <link name="tool"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="2"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="10" velocity="2"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="10" velocity="2"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="wrist_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="5" velocity="3"/>
  </joint>
  <joint name="palm_joint" type="fixed">
    <parent link="wrist_link"/><child link="palm_link"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <joint name="finger_left_joint" type="revolute">
    <parent link="palm_link"/><child link="finger_left_link"/>
    <origin xyz="0.03 0 0.01" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="1" velocity="1"/>
  </joint>
  <joint name="finger_right_joint" type="revolute">
    <parent link="palm_link"/><child link="finger_right_link"/>
    <origin xyz="-0.03 0 0.01" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="1" velocity="1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="linkage_joint" type="revolute">
    <parent link="finger_left_link"/><child link="linkage_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
    <mimic joint="finger_left_joint" multiplier="0.5" offset="0.01"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="palm_link"/><child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
</robot>

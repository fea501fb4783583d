<?xml version="1.0"?>
<!--
  A Delta robot: three motors on a base of radius 0.2 m, 120 degrees apart, each turning an
  upper arm of 0.2 m; each arm carries a parallelogram of two rods of 0.45 m, 0.06 m apart,
  with universal joints at the elbow and ball joints on a platform of radius 0.05 m, which
  the parallelograms keep level. The URDF is the spanning tree: the platform hangs from rod
  0a by three revolute joints (a ball joint), and robots/delta.toml closes the other five rods
  on the platform with ball closures: 18 joints, 15 closure equations, 3 degrees of
  freedom (the platform's position). Primitive geometry, no meshes.
-->
<robot name="delta">
  <link name="base_link">
    <visual><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><cylinder radius="0.23" length="0.02"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="arm0_joint" type="revolute"><parent link="base_link"/><child link="arm0"/><origin xyz="0.20000000000000001 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1.5" effort="10" velocity="6"/></joint>
  <link name="arm0">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.02"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.015 0.075 0.015"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/></inertial>
  </link>
  <joint name="rod0a_bend" type="revolute"><parent link="arm0"/><child link="rod0a_cross"/><origin xyz="0.20000000000000001 0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod0a_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod0a_splay" type="revolute"><parent link="rod0a_cross"/><child link="rod0a"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod0a">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod0a_end_joint" type="fixed"><parent link="rod0a"/><child link="rod0a_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod0a_end">
  </link>
  <joint name="platform_pitch" type="revolute"><parent link="rod0a"/><child link="platform_pitch_link"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="platform_pitch_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="platform_roll" type="revolute"><parent link="platform_pitch_link"/><child link="platform_roll_link"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1.2" upper="1.2" effort="10" velocity="6"/></joint>
  <link name="platform_roll_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="platform_yaw" type="revolute"><parent link="platform_roll_link"/><child link="platform"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.2" upper="1.2" effort="10" velocity="6"/></joint>
  <joint name="rod0b_bend" type="revolute"><parent link="arm0"/><child link="rod0b_cross"/><origin xyz="0.20000000000000001 -0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod0b_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod0b_splay" type="revolute"><parent link="rod0b_cross"/><child link="rod0b"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod0b">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod0b_end_joint" type="fixed"><parent link="rod0b"/><child link="rod0b_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod0b_end">
  </link>
  <joint name="arm1_joint" type="revolute"><parent link="base_link"/><child link="arm1"/><origin xyz="-0.099999999999999964 0.17320508075688776 0" rpy="0 0 2.0943951023931953"/><axis xyz="0 1 0"/><limit lower="-1" upper="1.5" effort="10" velocity="6"/></joint>
  <link name="arm1">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.02"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.015 0.075 0.015"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/></inertial>
  </link>
  <joint name="rod1a_bend" type="revolute"><parent link="arm1"/><child link="rod1a_cross"/><origin xyz="0.20000000000000001 0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod1a_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod1a_splay" type="revolute"><parent link="rod1a_cross"/><child link="rod1a"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod1a">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod1a_end_joint" type="fixed"><parent link="rod1a"/><child link="rod1a_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod1a_end">
  </link>
  <joint name="rod1b_bend" type="revolute"><parent link="arm1"/><child link="rod1b_cross"/><origin xyz="0.20000000000000001 -0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod1b_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod1b_splay" type="revolute"><parent link="rod1b_cross"/><child link="rod1b"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod1b">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod1b_end_joint" type="fixed"><parent link="rod1b"/><child link="rod1b_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod1b_end">
  </link>
  <joint name="arm2_joint" type="revolute"><parent link="base_link"/><child link="arm2"/><origin xyz="-0.10000000000000009 -0.17320508075688767 0" rpy="0 0 4.1887902047863905"/><axis xyz="0 1 0"/><limit lower="-1" upper="1.5" effort="10" velocity="6"/></joint>
  <link name="arm2">
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.02"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.015 0.075 0.015"/></geometry><material name="orange"><color rgba="0.95 0.45 0.10 1"/></material></visual>
    <inertial><origin xyz="0.1 0 0"/><mass value="0.3"/><inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/></inertial>
  </link>
  <joint name="rod2a_bend" type="revolute"><parent link="arm2"/><child link="rod2a_cross"/><origin xyz="0.20000000000000001 0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod2a_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod2a_splay" type="revolute"><parent link="rod2a_cross"/><child link="rod2a"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod2a">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod2a_end_joint" type="fixed"><parent link="rod2a"/><child link="rod2a_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod2a_end">
  </link>
  <joint name="rod2b_bend" type="revolute"><parent link="arm2"/><child link="rod2b_cross"/><origin xyz="0.20000000000000001 -0.029999999999999999 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/></joint>
  <link name="rod2b_cross">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/></inertial>
  </link>
  <joint name="rod2b_splay" type="revolute"><parent link="rod2b_cross"/><child link="rod2b"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.9" upper="0.9" effort="10" velocity="6"/></joint>
  <link name="rod2b">
    <visual><origin xyz="0.225 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.45"/></geometry><material name="blue"><color rgba="0.15 0.45 0.85 1"/></material></visual>
    <inertial><origin xyz="0.225 0 0"/><mass value="0.05"/><inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/></inertial>
  </link>
  <joint name="rod2b_end_joint" type="fixed"><parent link="rod2b"/><child link="rod2b_end"/><origin xyz="0.45000000000000001 0 0" rpy="0 0 0"/></joint>
  <link name="rod2b_end">
  </link>
  <link name="platform">
    <visual><origin xyz="-0.05 -0.03 -0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.015"/></geometry><material name="green"><color rgba="0.2 0.7 0.3 1"/></material></visual>
    <inertial><origin xyz="-0.05 -0.03 -0"/><mass value="0.2"/><inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/></inertial>
  </link>
  <joint name="platform_0b_joint" type="fixed"><parent link="platform"/><child link="platform_0b"/><origin xyz="0 -0.059999999999999998 0" rpy="0 0 0"/></joint>
  <link name="platform_0b">
  </link>
  <joint name="platform_1a_joint" type="fixed"><parent link="platform"/><child link="platform_1a"/><origin xyz="-0.10098076211353316 -0.0016987298107780519 0" rpy="0 0 0"/></joint>
  <link name="platform_1a">
  </link>
  <joint name="platform_1b_joint" type="fixed"><parent link="platform"/><child link="platform_1b"/><origin xyz="-0.049019237886466838 0.028301270189221933 0" rpy="0 0 0"/></joint>
  <link name="platform_1b">
  </link>
  <joint name="platform_2a_joint" type="fixed"><parent link="platform"/><child link="platform_2a"/><origin xyz="-0.049019237886466879 -0.088301270189221931 0" rpy="0 0 0"/></joint>
  <link name="platform_2a">
  </link>
  <joint name="platform_2b_joint" type="fixed"><parent link="platform"/><child link="platform_2b"/><origin xyz="-0.10098076211353317 -0.058301270189221904 0" rpy="0 0 0"/></joint>
  <link name="platform_2b">
  </link>
  <joint name="tool_joint" type="fixed"><parent link="platform"/><child link="tool"/><origin xyz="-0.050000000000000003 -0.029999999999999999 -0.02" rpy="0 0 0"/></joint>
  <link name="tool">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.008" length="0.03"/></geometry><material name="grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
  </link>
</robot>

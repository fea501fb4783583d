<?xml version="1.0"?>
<!--
  The 4-DOF SCARA of Kara & Mary, "Feedback-based IKP solution with SMC for robotic
  manipulators: the SCARA example", built from its DH Table 1:

      i   theta_i   d_i    a_i    alpha_i
      1   theta1    L12    L11    0
      2   theta2    0      L2     0
      3   0         d3     0      pi
      4   theta4    L4     0      0

  with L11 = 1, L12 = 0.1, L2 = 1, L4 = 1 [m]. Each DH row
  A_i = Rot(z, theta_i) Trans(0, 0, d_i) Trans(a_i, 0, 0) Rot(x, alpha_i) becomes a joint
  about (or along) its local z axis; the constant part of the row is the origin of the next
  joint. The tool frame then satisfies the paper's eq. (7):
      p = (L2 cos(t1 + t2) + L11 cos t1,  L2 sin(t1 + t2) + L11 sin t1,  L12 + d3 - L4),
      R = [[c, s, 0], [s, -c, 0], [0, 0, -1]] with c, s = cos, sin(t1 + t2 - t4).
  The geometry is primitive (boxes and cylinders) so the arm renders with no mesh files.
-->
<robot name="scara">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.45 0.10 1"/></material>
  <material name="link_blue"><color rgba="0.15 0.45 0.85 1"/></material>
  <material name="quill_green"><color rgba="0.20 0.70 0.30 1"/></material>
  <material name="tool_red"><color rgba="0.85 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.1"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <!-- DH row 1: Rot(z, theta1), then Trans(0, 0, L12) Trans(L11, 0, 0). -->
  <joint name="theta1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="3.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0.1" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.45" iyz="0" izz="0.45"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0.1" rpy="0 0 0"/>
      <geometry><box size="1.0 0.12 0.08"/></geometry>
      <material name="link_orange"/>
    </visual>
  </link>

  <!-- DH row 2: Rot(z, theta2), then Trans(L2, 0, 0). -->
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="60" velocity="3.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0.08" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.35"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0.08" rpy="0 0 0"/>
      <geometry><box size="1.0 0.10 0.06"/></geometry>
      <material name="link_blue"/>
    </visual>
  </link>

  <!-- DH row 3: Trans(0, 0, d3) (prismatic quill), then Rot(x, pi): the tool points down. -->
  <joint name="d3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.0" effort="200" velocity="1.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="quill_green"/>
    </visual>
  </link>

  <!-- DH row 4: Rot(z, theta4) about the flipped axis, then Trans(0, 0, L4). -->
  <joint name="theta4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="20" velocity="6.0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="quill_green"/>
    </visual>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.03"/></geometry>
      <material name="tool_red"/>
    </visual>
  </link>
</robot>

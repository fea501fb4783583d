<?xml version="1.0"?>
<!-- A planar four-bar linkage as a spanning tree: the crank and the coupler in one branch, the
     rocker in another, both pivoting about z on the ground link. Ground 0.4 m, crank 0.1 m,
     coupler 0.35 m, rocker 0.3 m (a Grashof crank-rocker: the crank turns fully). The loop is
     closed by feedback_ik.constraints.LoopClosure("coupler_tip", "rocker_tip"). -->
<robot name="four_bar">
  <link name="ground"/>
  <link name="crank"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="coupler"><inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="rocker"><inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="coupler_tip"/>
  <link name="rocker_tip"/>
  <joint name="crank_joint" type="revolute">
    <parent link="ground"/><child link="crank"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="10" velocity="10"/>
  </joint>
  <joint name="coupler_joint" type="revolute">
    <parent link="crank"/><child link="coupler"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="10" velocity="10"/>
  </joint>
  <joint name="coupler_tip_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_tip"/><origin xyz="0.35 0 0"/>
  </joint>
  <joint name="rocker_joint" type="revolute">
    <parent link="ground"/><child link="rocker"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="10" velocity="10"/>
  </joint>
  <joint name="rocker_tip_joint" type="fixed">
    <parent link="rocker"/><child link="rocker_tip"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>

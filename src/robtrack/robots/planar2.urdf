<?xml version="1.0"?>
<!-- The paper's planar 2-link arm (eqs. 30–33, Table 1's load σ = 1: m1 = m2 = 1 kg, r1 = r2 = 1 m,
     l1 = 2 m) as a URDF, for robtrack's serial_chain model. Uniform links: the centre of mass at
     r_i, inertia about it m_i r_i² / 3 about z (so 4/3 m_i r_i² about the joint). The arm moves in
     the horizontal x–y plane (gravity along −z is parallel to the joint axes: G = 0).
     Coordinates differ from the planar2 model: here q are relative joint angles, planar2 uses
     absolute link angles, q_abs = T q_rel with T = [[1, 0], [1, 1]]. The x and y inertias only
     make the links physical; they do not enter the planar dynamics. -->
<robot name="planar2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.3333333333333333" iyz="0" izz="0.3333333333333333"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.3333333333333333" iyz="0" izz="0.3333333333333333"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="100"/>
  </joint>
</robot>

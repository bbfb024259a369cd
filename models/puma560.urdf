<?xml version="1.0"?>
<!-- PUMA 560 of puma560.toml as URDF: joint origins from the modified DH
     rows, xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0).
     The lumped wrist body (payload of the DH table) is the fixed link "hand".
     URDF has no rotor inertia; friction is in <dynamics damping>. -->
<robot name="puma560">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0" ixz="0" iyy="0.0" iyz="0" izz="0.35"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 -0.016" rpy="0 0 0"/>
      <mass value="16.8"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 -0.07 0.014" rpy="0 0 0"/>
      <mass value="5.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.086"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0018" iyz="0" izz="0.0013"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0" ixz="0" iyy="0.0" iyz="0" izz="0.0"/>
    </inertial>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.062" rpy="0 0 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="link1_joint" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8623399732707004" upper="2.827433388230814" effort="100" velocity="3"/>
  </joint>
  <joint name="link2_joint" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0.234 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.7699111843077517" upper="0.6108652381980153" effort="100" velocity="3"/>
    <dynamics damping="27.63" friction="0"/>
  </joint>
  <joint name="link3_joint" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.432 0.0 -0.094" rpy="0.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.321287905152458" upper="2.478367537831948" effort="100" velocity="3"/>
    <dynamics damping="4.53" friction="0"/>
  </joint>
  <joint name="link4_joint" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="-0.02 -0.433 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="link5_joint" type="continuous">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="link6_joint" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="hand_mount" type="fixed">
    <parent link="link6"/>
    <child link="hand"/>
  </joint>
</robot>

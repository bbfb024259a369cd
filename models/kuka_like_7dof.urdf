<?xml version="1.0"?>
<!-- A 7-DOF arm with KUKA LBR iiwa 14-like kinematics and approximate masses.
     Not vendor data: a realistic 7-DOF test and benchmark case. -->
<robot name="kuka_like_7dof">
  <link name="link_0"><inertial><origin xyz="-0.1 0 0.07" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial></link>
  <link name="link_1"><inertial><origin xyz="0 -0.03 0.12" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.02"/></inertial></link>
  <link name="link_2"><inertial><origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.044"/></inertial></link>
  <link name="link_3"><inertial><origin xyz="0 0.03 0.13" rpy="0 0 0"/><mass value="3.0"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.075" iyz="0" izz="0.01"/></inertial></link>
  <link name="link_4"><inertial><origin xyz="0 0.067 0.034" rpy="0 0 0"/><mass value="2.7"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.029"/></inertial></link>
  <link name="link_5"><inertial><origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/><mass value="1.7"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.005"/></inertial></link>
  <link name="link_6"><inertial><origin xyz="0 0.0006 0.0004" rpy="0 0 0"/><mass value="1.8"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/></inertial></link>
  <link name="link_7"><inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="tool0"/>
  <joint name="joint_1" type="revolute"><parent link="link_0"/><child link="link_1"/><origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_2" type="revolute"><parent link="link_1"/><child link="link_2"/><origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_3" type="revolute"><parent link="link_2"/><child link="link_3"/><origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_4" type="revolute"><parent link="link_3"/><child link="link_4"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_5" type="revolute"><parent link="link_4"/><child link="link_5"/><origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_6" type="revolute"><parent link="link_5"/><child link="link_6"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="joint_7" type="revolute"><parent link="link_6"/><child link="link_7"/><origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="300" velocity="1.5"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link_7"/><child link="tool0"/><origin xyz="0 0 0.045"/></joint>
</robot>

<?xml version="1.0"?>
<!-- A 3-DOF arm with a parallel gripper whose second finger mimics the first
     (finger_right = -1 * finger_left + 0), as published gripper URDFs write it,
     and a wrist-tilt joint that mimics the elbow with a gear ratio and offset.
     dynreg folds both mimics: 5 moving joints, 3 coordinates
     (shoulder, elbow, finger_left). Test model for the mimic folding; the
     values are illustrative, not a real product's. -->
<robot name="gripper_mimic">
  <link name="base"/>
  <link name="upper_arm">
    <inertial><origin xyz="0.2 0 0.02" rpy="0 0.1 0"/><mass value="3.2"/>
      <inertia ixx="0.012" ixy="0.001" ixz="0" iyy="0.061" iyz="0" izz="0.058"/></inertial>
  </link>
  <link name="forearm">
    <inertial><origin xyz="0.15 0.01 0" rpy="0.2 0 0"/><mass value="1.9"/>
      <inertia ixx="0.006" ixy="0" ixz="0.0005" iyy="0.021" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="wrist">
    <inertial><origin xyz="0.03 0 0"/><mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0007"/></inertial>
  </link>
  <link name="finger_left">
    <inertial><origin xyz="0.02 0.01 0"/><mass value="0.08"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="2e-5"/></inertial>
  </link>
  <link name="finger_right">
    <inertial><origin xyz="0.02 -0.01 0"/><mass value="0.08"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="2e-5"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper_arm"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/><dynamics damping="0.8" friction="0.4"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/><origin xyz="0.45 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="2"/><dynamics damping="0.5" friction="0.3"/>
  </joint>
  <joint name="wrist_tilt" type="revolute">
    <parent link="forearm"/><child link="wrist"/><origin xyz="0.35 0 0" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/><dynamics damping="0.1" friction="0.05"/>
    <mimic joint="elbow" multiplier="-0.5" offset="0.1"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="wrist"/><child link="finger_left"/><origin xyz="0.08 0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/><dynamics damping="2" friction="1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="wrist"/><child link="finger_right"/><origin xyz="0.08 -0.01 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="20" velocity="0.1"/><dynamics damping="2" friction="1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="0"/>
  </joint>
</robot>

<?xml version="1.0"?>
<!-- Test arm with prismatic, continuous, fixed and revolute joints (nq != nv). -->
<robot name="mixed_joints">
  <link name="base_link"/>
  <joint name="slide" type="prismatic">
    <parent link="base_link"/><child link="carriage"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="200" velocity="1.0"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="turn" type="continuous">
    <parent link="carriage"/><child link="turret"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit effort="50" velocity="3.0"/>
  </joint>
  <link name="turret">
    <inertial><origin xyz="0.02 0.01 0.05" rpy="0.1 0.2 0.3"/><mass value="1.2"/>
      <inertia ixx="0.011" ixy="0.001" ixz="0.0005" iyy="0.012" iyz="0.0002" izz="0.009"/></inertial>
  </link>
  <joint name="bracket" type="fixed">
    <parent link="turret"/><child link="bracket_link"/>
    <origin xyz="0.05 0 0.1" rpy="0 0.3 0"/>
  </joint>
  <link name="bracket_link">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="bracket_link"/><child link="forearm"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="30" velocity="3.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="forearm"/><child link="hand"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit effort="10" velocity="5.0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.03 0 0.01"/><mass value="0.4"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0007"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/><child link="tool"/><origin xyz="0.08 0 0"/>
  </joint>
  <link name="tool"/>
</robot>

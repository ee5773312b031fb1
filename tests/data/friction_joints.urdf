<?xml version="1.0"?>
<!-- Test arm whose joints all carry <dynamics damping friction>: revolute, prismatic and
     continuous (nq = 4, nv = 3), for the friction columns of the regressors. -->
<robot name="friction_joints">
  <link name="base_link"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="4.0"/>
    <dynamics damping="0.7" friction="1.3"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.2 0 0.01" rpy="0.1 0 0.2"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.03" iyz="0" izz="0.031"/></inertial>
  </link>
  <joint name="extend" type="prismatic">
    <parent link="upper"/><child link="slider"/>
    <origin xyz="0.4 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="150" velocity="0.5"/>
    <dynamics damping="4.0" friction="2.5"/>
  </joint>
  <link name="slider">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.6"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="spin" type="continuous">
    <parent link="slider"/><child link="wheel"/>
    <origin xyz="0.1 0 0" rpy="0 0.4 0"/><axis xyz="1 0 0"/>
    <limit effort="10" velocity="8.0"/>
    <dynamics damping="0.05" friction="0.3"/>
  </joint>
  <link name="wheel">
    <inertial><origin xyz="0.01 0.02 0"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="wheel"/><child link="tool"/><origin xyz="0.05 0 0"/>
  </joint>
  <link name="tool"/>
</robot>

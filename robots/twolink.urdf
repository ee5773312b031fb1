<?xml version="1.0"?>
<!-- The two-link arm of the RFEL paper (Section 4): l1 = l2 = 1 m, point masses m1 = m2 = 1 kg at the link ends, planar in x-z, gravity -z; joint angles from +x towards +z (axes along -y). -->
<robot name="twolink">
  <material name="link1"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="link2"><color rgba="0.90 0.50 0.15 1"/></material>
  <material name="link3"><color rgba="0.30 0.70 0.35 1"/></material>
  <material name="mass"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="base"><color rgba="0.55 0.55 0.55 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.08"/></geometry>
      <material name="base"/>
    </visual>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
      <material name="link1"/>
    </visual>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="mass"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="300" velocity="20"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
      <material name="link2"/>
    </visual>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="mass"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="300" velocity="20"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>

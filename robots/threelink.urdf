<?xml version="1.0"?>
<!-- A planar three-link arm (rfel_pin's own design): uniform rods of lengths 0.6/0.5/0.4 m and masses 1.5/1.0/0.5 kg, planar in x-z, gravity -z, axes along -y like the two-link arm. -->
<robot name="threelink">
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
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00015000000000000001" ixy="0" ixz="0" iyy="0.045" iyz="0" izz="0.045"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.6"/></geometry>
      <material name="link1"/>
    </visual>
    <visual>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="mass"/>
    </visual>
    <collision>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.6"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="120" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.02083333" iyz="0" izz="0.02083333"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="link2"/>
    </visual>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="mass"/>
    </visual>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="60" velocity="10"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="0.00666667" iyz="0" izz="0.00666667"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.4"/></geometry>
      <material name="link3"/>
    </visual>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="mass"/>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="10"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>

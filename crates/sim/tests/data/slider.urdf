<?xml version="1.0"?>
<!-- A test arm with a prismatic joint between two revolute ones, one of them about an
     oblique axis: checks that joint forces and torques reach exactly their own coordinate. -->
<robot name="slider">
  <link name="slider_base">
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="turn" type="revolute">
    <parent link="slider_base"/>
    <child link="column"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <link name="column">
    <inertial>
      <origin xyz="0.02 0.01 0.2"/>
      <mass value="3"/>
      <inertia ixx="0.04" ixy="0.001" ixz="0" iyy="0.04" iyz="0" izz="0.005"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.2"/>
      <geometry><capsule radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="column"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.4" rpy="0.3 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.4" effort="100" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.1 0 0.02"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <collision>
      <origin xyz="0.1 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.04" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="carriage"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="20" velocity="3"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.05 0 0.03"/>
      <mass value="1"/>
      <inertia ixx="0.003" ixy="0" ixz="0.0005" iyy="0.004" iyz="0" izz="0.002"/>
    </inertial>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.03" length="0.1"/></geometry>
    </collision>
  </link>
</robot>

<?xml version="1.0"?>
<!--
  Planar 3-link arm for workcell: three revolute joints about parallel z axes, links of
  a1 = a2 = a3 = 0.3 m along each link's x axis (reach 0.9 m). Each link is a uniform thin
  rod of 1 kg: centre of mass at its middle, inertia m L^2 / 12 = 0.0075 kg m^2 about the
  axes across it (0.0001 about its own axis).
  With the base upright the arm moves in the horizontal plane and gravity does not load the
  joints; a scene turns the base by 90 degrees about x to move it in a vertical plane.
  Collision geometry (ours): one capsule of radius 0.025 m per link, base sphere 0.05 m.
-->
<robot name="planar3">
  <material name="planar_orange"><color rgba="0.95 0.55 0.1 1"/></material>
  <material name="planar_dark"><color rgba="0.25 0.25 0.28 1"/></material>

  <link name="planar_base">
    <!-- fixed base -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="planar_dark"/>
    </visual>
  </link>

  <joint name="planar_joint_1" type="revolute">
    <parent link="planar_base"/>
    <child link="planar_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="3"/>
  </joint>

  <link name="planar_link_1">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.025" length="0.22"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.22"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.26 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
  </link>

  <joint name="planar_joint_2" type="revolute">
    <parent link="planar_link_1"/>
    <child link="planar_link_2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="30" velocity="3"/>
  </joint>

  <link name="planar_link_2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.025" length="0.22"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.22"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.26 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
  </link>

  <joint name="planar_joint_3" type="revolute">
    <parent link="planar_link_2"/>
    <child link="planar_link_3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="15" velocity="3"/>
  </joint>

  <link name="planar_link_3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.025" length="0.22"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.22"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
    <visual>
      <origin xyz="0.26 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="planar_orange"/>
    </visual>
  </link>

  <joint name="planar_joint_ee" type="fixed">
    <parent link="planar_link_3"/>
    <child link="planar_ee"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>

  <link name="planar_ee">
    <!-- end-effector frame at the tip of link 3 -->
  </link>
</robot>

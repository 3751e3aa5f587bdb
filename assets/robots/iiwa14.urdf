<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, written for workcell from the kinematic and inertial data in
  the project's reference notes (joint origins, limits, velocity and torque limits, link
  masses, centres of mass and principal inertias as published for this robot).
  All joints are revolute about the child link's z axis. At q = 0 the axes A2, A4, A6 and
  the flange sit at 0.360, 0.780, 1.180 and 1.306 m.

  Collision geometry (ours): one capsule per link, covering the link housing:
    link_0 r 0.080 | link_1 r 0.075 | link_2 r 0.075 | link_3 r 0.070 | link_4 r 0.070
    link_5 r 0.065 | link_6 r 0.060 | link_7 r 0.045   (metres)
  Capsules of links two apart do not touch at q = 0. Visuals: cylinders with end spheres.
-->
<robot name="iiwa14">
  <material name="iiwa_grey"><color rgba="0.82 0.82 0.8 1"/></material>
  <material name="iiwa_orange"><color rgba="1 0.42 0.04 1"/></material>
  <material name="iiwa_dark"><color rgba="0.25 0.25 0.25 1"/></material>

  <link name="iiwa_link_0">
    <!-- base, welded to the world; no inertial (it never moves) -->
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><capsule radius="0.08" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.02"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
  </link>

  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="320" velocity="1.48353"/>
  </joint>

  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="5.76"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.0123"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><capsule radius="0.075" length="0.16"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.16"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
  </link>

  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="320" velocity="1.48353"/>
  </joint>

  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/>
      <mass value="6.35"/>
      <inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.0304" iyz="0" izz="0.011"/>
    </inertial>
    <collision>
      <origin xyz="0 0.085 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.075" length="0.17"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.085 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.075" length="0.17"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0.17 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
  </link>

  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="176" velocity="1.74533"/>
  </joint>

  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.12775" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.1755"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.12775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.1755"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
  </link>

  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="176" velocity="1.309"/>
  </joint>

  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.0164" iyz="0" izz="0.006"/>
    </inertial>
    <collision>
      <origin xyz="0 0.08 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.07" length="0.16"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.08 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.07" length="0.16"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0.16 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
  </link>

  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="110" velocity="2.26893"/>
  </joint>

  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.105" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.13"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
  </link>

  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="40" velocity="2.35619"/>
  </joint>

  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 0.0006 0.0004" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/>
    </inertial>
    <collision>
      <origin xyz="0 0.03 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.06" length="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.03 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.06" length="0.06"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0.06 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
  </link>

  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05433" upper="3.05433" effort="40" velocity="2.35619"/>
  </joint>

  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.03"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
  </link>

  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>

  <link name="iiwa_link_ee">
    <!-- media flange: the end-effector frame -->
  </link>
</robot>

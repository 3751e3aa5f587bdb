<?xml version="1.0"?>
<!--
  7-DOF anthropomorphic arm for workcell: spherical shoulder (joints 1-3, intersecting
  axes), elbow (joint 4), spherical wrist (joints 5-7, intersecting axes). Link lengths:
  base to shoulder 0.45 m, upper arm 0.327 m, forearm 0.322 m, wrist to end effector 0.3 m.

  Layout (standard Denavit-Hartenberg, theta = q, no offsets):
      joint   d       a   alpha
        1     0.45    0   -pi/2     shoulder roll (about the vertical)
        2     0       0   +pi/2     shoulder pitch
        3     0.327   0   -pi/2     upper-arm roll
        4     0       0   +pi/2     elbow pitch
        5     0.322   0   -pi/2     forearm roll
        6     0       0   +pi/2     wrist pitch
        7     0.3     0    0        flange roll
  At q = 0 the arm points straight up (a singular, stretched pose). Each URDF link frame is
  DH frame k-1 turned by q_k; the next joint sits at Tz(d) Tx(a) Rx(alpha).
  Limits: +-pi for the roll joints, +-2 rad for the pitch joints.

  MASSES AND INERTIAS ARE ESTIMATES: 4 kg column, 3 kg upper arm, 2 kg forearm, 1 kg tool,
  0.5 kg at each joint housing (solid cylinders and spheres of the collision volumes).

  Collision geometry (ours), radii in metres: base 0.06, column 0.065, shoulder 0.07,
  upper arm 0.06, elbow 0.06, forearm 0.05, wrist 0.05, tool 0.04.
-->
<robot name="anthro7">
  <material name="anthro_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="anthro_white"><color rgba="0.9 0.9 0.92 1"/></material>
  <material name="anthro_dark"><color rgba="0.25 0.25 0.28 1"/></material>

  <link name="anthro_base">
    <!-- fixed base; no inertial (it never moves) -->
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="anthro_dark"/>
    </visual>
  </link>

  <joint name="anthro_joint_1" type="revolute">
    <parent link="anthro_base"/>
    <child link="anthro_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="2"/>
  </joint>

  <link name="anthro_link_1">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.05755833333333334" ixy="0" ixz="0" iyy="0.05755833333333334" iyz="0" izz="0.00845"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.26"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.26"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.38" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="anthro_white"/>
    </visual>
  </link>

  <joint name="anthro_joint_2" type="revolute">
    <parent link="anthro_link_1"/>
    <child link="anthro_link_2"/>
    <origin xyz="0 0 0.45" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>

  <link name="anthro_link_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00098" ixy="0" ixz="0" iyy="0.00098" iyz="0" izz="0.00098"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="anthro_blue"/>
    </visual>
  </link>

  <joint name="anthro_joint_3" type="revolute">
    <parent link="anthro_link_2"/>
    <child link="anthro_link_3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="60" velocity="2"/>
  </joint>

  <link name="anthro_link_3">
    <inertial>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0252" ixy="0" ixz="0" iyy="0.0252" iyz="0" izz="0.0054"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.18"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="anthro_white"/>
    </visual>
  </link>

  <joint name="anthro_joint_4" type="revolute">
    <parent link="anthro_link_3"/>
    <child link="anthro_link_4"/>
    <origin xyz="0 0 0.327" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="60" velocity="2.5"/>
  </joint>

  <link name="anthro_link_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00072" ixy="0" ixz="0" iyy="0.00072" iyz="0" izz="0.00072"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="anthro_blue"/>
    </visual>
  </link>

  <joint name="anthro_joint_5" type="revolute">
    <parent link="anthro_link_4"/>
    <child link="anthro_link_5"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="30" velocity="3"/>
  </joint>

  <link name="anthro_link_5">
    <inertial>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.01625" ixy="0" ixz="0" iyy="0.01625" iyz="0" izz="0.0025"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.18"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.18"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="anthro_white"/>
    </visual>
  </link>

  <joint name="anthro_joint_6" type="revolute">
    <parent link="anthro_link_5"/>
    <child link="anthro_link_6"/>
    <origin xyz="0 0 0.322" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="15" velocity="3"/>
  </joint>

  <link name="anthro_link_6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="anthro_blue"/>
    </visual>
  </link>

  <joint name="anthro_joint_7" type="revolute">
    <parent link="anthro_link_6"/>
    <child link="anthro_link_7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="15" velocity="3"/>
  </joint>

  <link name="anthro_link_7">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.006933333333333334" ixy="0" ixz="0" iyy="0.006933333333333334" iyz="0" izz="0.0008"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="anthro_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="anthro_white"/>
    </visual>
  </link>

  <joint name="anthro_joint_ee" type="fixed">
    <parent link="anthro_link_7"/>
    <child link="anthro_ee"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>

  <link name="anthro_ee">
    <!-- end-effector frame, 0.3 m beyond the wrist centre -->
  </link>
</robot>

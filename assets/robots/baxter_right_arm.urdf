<?xml version="1.0"?>
<!--
  Rethink Robotics Baxter, right arm, written for workcell from the published standard
  Denavit-Hartenberg model (d, a, alpha, theta offset per joint S0..W2) and the mounting of
  the right arm on the torso: (0.063534, -0.25966, 0.119) m, then Rz(-pi/4).

  Each URDF link frame is DH frame k-1 turned by the joint angle; the next joint sits at
  Rz(offset) Tz(d) Tx(a) Rx(alpha), which is how the DH offsets (S1: +pi/2) enter.
  Joint limits as published; effort 50 N m (shoulder, elbow) and 15 N m (wrist); speeds
  1.5 rad/s (shoulder, elbow) and 4.0 rad/s (wrist).

  MASSES AND INERTIAS ARE ESTIMATES (19.65 kg in all, decreasing towards the wrist):
  solid cylinders and spheres of the collision volumes below. The torso is massless here:
  it is welded to the world and its mass never enters the arm's dynamics.

  Collision geometry (ours), radii in metres: torso 0.14, upper shoulder 0.075, lower
  shoulder 0.075, upper elbow 0.07, lower elbow 0.07, upper forearm 0.06, lower forearm
  0.06, wrist 0.05.
-->
<robot name="baxter_right_arm">
  <material name="baxter_red"><color rgba="0.7 0.08 0.08 1"/></material>
  <material name="baxter_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="baxter_grey"><color rgba="0.55 0.55 0.55 1"/></material>

  <link name="torso">
    <!-- torso, fixed; the scene places it on a pedestal (about 0.9 m to the shoulders) -->
    <collision>
      <origin xyz="0 0 -0.275" rpy="0 0 0"/>
      <geometry><capsule radius="0.14" length="0.55"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.14" length="0.55"/></geometry>
      <material name="baxter_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.55" rpy="0 0 0"/>
      <geometry><sphere radius="0.14"/></geometry>
      <material name="baxter_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.14"/></geometry>
      <material name="baxter_grey"/>
    </visual>
  </link>

  <joint name="right_arm_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="right_arm_mount"/>
    <origin xyz="0.063534 -0.25966 0.119" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <link name="right_arm_mount">
    <!-- standard DH frame 0 of the right arm -->
  </link>

  <joint name="right_s0" type="revolute">
    <parent link="right_arm_mount"/>
    <child link="right_upper_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7016" upper="1.7016" effort="50" velocity="1.5"/>
  </joint>

  <link name="right_upper_shoulder">
    <inertial>
      <origin xyz="0.02 0 0.15" rpy="0 0 0"/>
      <mass value="5.7"/>
      <inertia ixx="0.050765625" ixy="0" ixz="0" iyy="0.050765625" iyz="0" izz="0.01603125"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><capsule radius="0.075" length="0.17"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.17"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin xyz="0.0345 0 0.27035" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.075" length="0.069"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.0345 0 0.27035" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.075" length="0.069"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.27035" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0.069 0 0.27035" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="baxter_red"/>
    </visual>
  </link>

  <joint name="right_s1" type="revolute">
    <parent link="right_upper_shoulder"/>
    <child link="right_lower_shoulder"/>
    <origin xyz="0.069 0 0.27035" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" effort="50" velocity="1.5"/>
  </joint>

  <link name="right_lower_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.0072" ixy="0" ixz="0" iyy="0.0072" iyz="0" izz="0.0072"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="baxter_black"/>
    </visual>
  </link>

  <joint name="right_e0" type="revolute">
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0541" upper="3.0541" effort="50" velocity="1.5"/>
  </joint>

  <link name="right_upper_elbow">
    <inertial>
      <origin xyz="0.01 0 0.2" rpy="0 0 0"/>
      <mass value="4.3"/>
      <inertia ixx="0.0517075" ixy="0" ixz="0" iyy="0.0517075" iyz="0" izz="0.010535"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.14"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin xyz="0.0345 0 0.36435" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.07" length="0.069"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.0345 0 0.36435" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.069"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.36435" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0.069 0 0.36435" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="baxter_red"/>
    </visual>
  </link>

  <joint name="right_e1" type="revolute">
    <parent link="right_upper_elbow"/>
    <child link="right_lower_elbow"/>
    <origin xyz="0.069 0 0.36435" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" effort="50" velocity="1.5"/>
  </joint>

  <link name="right_lower_elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.004116" ixy="0" ixz="0" iyy="0.004116" iyz="0" izz="0.004116"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="baxter_black"/>
    </visual>
  </link>

  <joint name="right_w0" type="revolute">
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4"/>
  </joint>

  <link name="right_upper_forearm">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.02574" ixy="0" ixz="0" iyy="0.02574" iyz="0" izz="0.00396"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.16"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.31" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <collision>
      <origin xyz="0.005 0 0.37429" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.06" length="0.01"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.005 0 0.37429" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.01"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.37429" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="baxter_red"/>
    </visual>
    <visual>
      <origin xyz="0.01 0 0.37429" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="baxter_red"/>
    </visual>
  </link>

  <joint name="right_w1" type="revolute">
    <parent link="right_upper_forearm"/>
    <child link="right_lower_forearm"/>
    <origin xyz="0.01 0 0.37429" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707" upper="2.094" effort="15" velocity="4"/>
  </joint>

  <link name="right_lower_forearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.002304" ixy="0" ixz="0" iyy="0.002304" iyz="0" izz="0.002304"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="baxter_black"/>
    </visual>
  </link>

  <joint name="right_w2" type="revolute">
    <parent link="right_lower_forearm"/>
    <child link="right_wrist"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4"/>
  </joint>

  <link name="right_wrist">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.002177083333333334" ixy="0" ixz="0" iyy="0.002177083333333334" iyz="0" izz="0.0006875"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.07"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.07"/></geometry>
      <material name="baxter_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="baxter_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="baxter_black"/>
    </visual>
  </link>

  <joint name="right_hand_joint" type="fixed">
    <parent link="right_wrist"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0.229525" rpy="0 0 0"/>
  </joint>

  <link name="right_hand">
    <!-- tool flange: the end-effector frame -->
  </link>
</robot>

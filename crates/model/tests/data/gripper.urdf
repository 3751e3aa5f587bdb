<?xml version="1.0"?>
<!-- A two-joint arm with a parallel gripper: the right finger mirrors the left one
     (a mimic joint, multiplier -1), and a thumb follows the wrist, which carries it
     (multiplier 0.5, offset 0.1), so a master also lies on its follower's chain. -->
<robot name="gripper_arm">
  <link name="base">
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="80" velocity="2"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.15 0 0.02"/>
      <mass value="3"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="upper"/>
    <child link="hand"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="2"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <collision>
      <origin xyz="0.05 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="hand"/>
    <child link="left_finger"/>
    <origin xyz="0.1 0.02 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="left_finger">
    <inertial>
      <origin xyz="0.03 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="hand"/>
    <child link="right_finger"/>
    <origin xyz="0.1 -0.02 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="20" velocity="0.2"/>
    <mimic joint="finger_left" multiplier="-1"/>
  </joint>
  <link name="right_finger">
    <inertial>
      <origin xyz="0.03 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="thumb" type="revolute">
    <parent link="hand"/>
    <child link="thumb_link"/>
    <origin xyz="0.05 0 0.04"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.5" effort="5" velocity="2"/>
    <mimic joint="wrist" multiplier="0.5" offset="0.1"/>
  </joint>
  <link name="thumb_link">
    <inertial>
      <origin xyz="0 0.02 0.03"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>
</robot>

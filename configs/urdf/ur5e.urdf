<?xml version="1.0"?>
<!-- UR5e kinematics from Universal Robots' published DH parameters (d1 0.1625, a2 -0.425,
     a3 -0.3922, d4 0.1333, d5 0.0997, d6 0.0996), laid out as ROS ur_description lays out
     the UR5 (joint zero as on the controller). Cylinders stand in for the meshes. A real arm
     should use its own factory calibration (ur_calibration) for millimetre accuracy. -->
<robot name="ur5e">
  <link name="base_link">
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="shoulder_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.15"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="upper_arm_link">
    <visual><origin xyz="0 0 0.2125" rpy="0 0 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0.2125" rpy="0 0 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="forearm_link">
    <visual><origin xyz="0 0 0.196" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.392"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0.196" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.392"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="wrist_1_link">
    <visual><origin xyz="0 0.06 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.038" length="0.12"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0.06 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.038" length="0.12"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="wrist_2_link">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.038" length="0.11"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.038" length="0.11"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="wrist_3_link">
    <visual><origin xyz="0 0.08 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.038" length="0.04"/></geometry><material name="grey"><color rgba="0.75 0.77 0.8 1"/></material></visual>
    <collision><origin xyz="0 0.08 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.038" length="0.04"/></geometry></collision>
    <inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="150" velocity="3.1415926"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.138 0" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="150" velocity="3.1415926"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.131 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="150" velocity="3.1415926"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.3922" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="28" velocity="3.1415926"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.1263 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="28" velocity="3.1415926"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.2831853" upper="6.2831853" effort="28" velocity="3.1415926"/>
  </joint>
  <link name="tool0"/>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0996 0" rpy="-1.5707963 0 0"/>
  </joint>
</robot>

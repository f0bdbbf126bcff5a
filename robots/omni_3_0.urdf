<?xml version="1.0"?>
<!--
  omni_3_0: an RTR arm on a (3,0) omnidirectional platform, made for this project (not a
  vendor's robot). Its description for the generator is robots/omni_3_0.json, which references
  this file and states the drive kind and the roller angles (URDF has no element for either).

  Platform: a chassis (the root link) carried by three omni wheels 120 degrees apart, their
  centres 0.4 m from the chassis origin at wheel height, radius 0.1 m, each wheel axis pointing
  radially out (so each wheel rolls tangentially). The chassis mass centre is off its origin and
  its inertia is full, so that the test exercises every term.

  Arm (RTR): theta1 revolute about the chassis vertical, theta2 prismatic lift, theta3 elbow
  about a horizontal axis, with the rtr_2_0 arm's shape at a smaller scale.
-->
<robot name="omni_3_0">
  <link name="chassis">
    <inertial>
      <origin xyz="0.03 -0.02 0.15" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.9" ixy="0.02" ixz="-0.03" iyy="1.0" iyz="0.01" izz="1.6"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.45" length="0.2"/></geometry>
    </collision>
  </link>

  <link name="wheel_a">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wheel_a_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_a"/>
    <origin xyz="0.4 0.0 0" rpy="0 0 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" velocity="40"/>
  </joint>

  <link name="wheel_b">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wheel_b_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_b"/>
    <origin xyz="-0.19999999999999993 0.3464101615137755 0" rpy="0 0 2.0943951023931953"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" velocity="40"/>
  </joint>

  <link name="wheel_c">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wheel_c_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_c"/>
    <origin xyz="-0.20000000000000018 -0.34641016151377535 0" rpy="0 0 4.1887902047863905"/>
    <axis xyz="1 0 0"/>
    <limit effort="40" velocity="40"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.005 0.12" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.08" ixy="0.004" ixz="0.006" iyy="0.09" iyz="-0.003" izz="0.03"/>
    </inertial>
  </link>
  <joint name="theta1" type="revolute">
    <parent link="chassis"/>
    <child link="link1"/>
    <origin xyz="0.05 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="60" velocity="3"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.05 0.0 0.02" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.012" ixy="0.001" ixz="0.0" iyy="0.015" iyz="0.0005" izz="0.01"/>
    </inertial>
  </link>
  <joint name="theta2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.6" effort="150" velocity="0.5"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.15 0.005 0.0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0.0004" ixz="-0.0006" iyy="0.012" iyz="0.0002" izz="0.012"/>
    </inertial>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="30" velocity="3"/>
  </joint>
</robot>

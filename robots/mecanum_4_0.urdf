<?xml version="1.0"?>
<!--
  mecanum_4_0: an RTR arm on a (3,0) platform with four mecanum wheels, made for this project
  (not a vendor's robot; the layout of a youBot-class base). Its description for the generator
  is robots/mecanum_4_0.json, which references this file and states the drive kind and the
  roller angles (URDF has no element for either).

  Platform: a chassis (the root link) on four mecanum wheels of radius 0.1 m at (+-0.3, +-0.25)
  m from the chassis origin, at wheel height, every wheel axis along the chassis y axis. The
  rollers make +-45 degrees with the rolling direction in the usual X pattern (front-left and
  rear-right -pi/4, front-right and rear-left +pi/4). Four wheel rates for three degrees of
  freedom: the platform is over-actuated. The chassis mass centre is off its origin and its
  inertia is full, and the wheels are not identical, so that the test exercises every term.

  Arm (RTR): the arm of omni_3_0.
-->
<robot name="mecanum_4_0">
  <link name="chassis">
    <inertial>
      <origin xyz="0.04 0.015 0.14" rpy="0 0 0"/>
      <mass value="22.0"/>
      <inertia ixx="0.8" ixy="0.015" ixz="-0.02" iyy="1.1" iyz="0.012" izz="1.5"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.7 0.4 0.2"/></geometry>
    </collision>
  </link>

  <link name="wheel_fl">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0035" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fl_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_fl"/>
    <origin xyz="0.3 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="30" velocity="40"/>
  </joint>

  <link name="wheel_fr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.0035" ixy="0" ixz="0" iyy="0.00625" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fr_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_fr"/>
    <origin xyz="0.3 -0.25 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="30" velocity="40"/>
  </joint>

  <link name="wheel_rl">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.15"/>
      <inertia ixx="0.0035" ixy="0" ixz="0" iyy="0.00575" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rl_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_rl"/>
    <origin xyz="-0.3 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="30" velocity="40"/>
  </joint>

  <link name="wheel_rr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0035" ixy="0" ixz="0" iyy="0.0065" iyz="0" izz="0.0035"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rr_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_rr"/>
    <origin xyz="-0.3 -0.25 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="30" velocity="40"/>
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

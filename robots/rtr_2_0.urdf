<?xml version="1.0"?>
<!--
  rtr_2_0: the paper's mobile manipulator, an RTR arm on a (2,0) differential-drive platform.

  Platform: two drive wheels on the root link `chassis`, right wheel first, radius r = 2 and half
  track b = 1, so that the paper's normalized kinematics v = phi1dot + phi2dot and
  w = phi1dot - phi2dot hold exactly (v = r (phi_r + phi_l) / 2, w = r (phi_r - phi_l) / (2 b)).
  Both wheel axes point along +y of the chassis, so a positive wheel rate rolls the robot forward.
  The chassis frame origin is 0.3 m behind the axle midpoint and the chassis mass centre is a
  further 0.5 m behind it, so the platform's mass centre is off the wheel axle. One passive caster
  (a swivel about the vertical and a small wheel) carries the rear; it is locked by the generator
  and merged into the chassis. A fixed `battery` link is merged into the chassis as well.

  Arm (RTR): theta1 revolute about the chassis vertical, theta2 prismatic lift along the vertical
  (0 to 1.5 m), theta3 elbow revolute about a horizontal axis (the link's y axis). Every body has a
  full (non-diagonal) inertia tensor about its mass centre. The paper's desired arm posture
  (pi/2, 1, pi/2) lies inside the joint limits.
-->
<robot name="rtr_2_0">
  <link name="chassis">
    <inertial>
      <origin xyz="-0.5 0.02 0.3" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="2.5" ixy="0.1" ixz="-0.2" iyy="3.0" iyz="0.05" izz="4.0"/>
    </inertial>
    <collision>
      <origin xyz="-0.5 0 0.3" rpy="0 0 0"/>
      <geometry><box size="1.6 1.6 0.6"/></geometry>
    </collision>
  </link>

  <link name="battery">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.15"/>
    </inertial>
  </link>
  <joint name="battery_mount" type="fixed">
    <parent link="chassis"/>
    <child link="battery"/>
    <origin xyz="-0.7 0 0.1" rpy="0 0 0.3"/>
  </joint>

  <link name="wheel_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="2.0067" ixy="0" ixz="0" iyy="4.0" iyz="0" izz="2.0067"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="2.0" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_right"/>
    <origin xyz="0.3 -1.0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="2.0067" ixy="0" ixz="0" iyy="4.0" iyz="0" izz="2.0067"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="2.0" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="chassis"/>
    <child link="wheel_left"/>
    <origin xyz="0.3 1.0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="caster_swivel">
    <inertial>
      <origin xyz="-0.05 0 -0.8" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="caster_swivel_joint" type="continuous">
    <parent link="chassis"/>
    <child link="caster_swivel"/>
    <origin xyz="-1.2 0 -0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="caster_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.5" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="caster_wheel_joint" type="continuous">
    <parent link="caster_swivel"/>
    <child link="caster_wheel"/>
    <origin xyz="-0.1 0 -1.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.02 0.01 0.25" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.30" ixy="0.01" ixz="0.02" iyy="0.32" iyz="-0.01" izz="0.10"/>
    </inertial>
  </link>
  <joint name="theta1" type="revolute">
    <parent link="chassis"/>
    <child link="link1"/>
    <origin xyz="-0.2 0 0.8" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="200" velocity="3"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.1 0.0 0.05" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0.005" ixz="0.0" iyy="0.06" iyz="0.002" izz="0.04"/>
    </inertial>
  </link>
  <joint name="theta2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="1.5" effort="500" velocity="1"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.3 0.01 0.0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0.002" ixz="-0.003" iyy="0.08" iyz="0.001" izz="0.08"/>
    </inertial>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="100" velocity="3"/>
  </joint>
</robot>

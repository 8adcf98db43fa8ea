<?xml version="1.0"?>
<!--
  DENSO VS6354B 6-axis arm plus one added revolute joint (7 DOF), as used in
  "Force Compensating Trajectories for Redundant Robots: Experimental Results".
  A reconstruction: see models/README.md for the joint table and the source of every number.
  Lengths from the paper: h1 = 0.1, h2 = 0.255, h3 = 0.085, d4 = 0.285, d6 = 0.01, p = 0.1 (m).
  Zero configuration: base x forward, z up; upper arm vertical, forearm along +x.
  Inertias are those of solid cylinders of the stated mass, radius and length about their centre.
-->
<robot name="vs6354b_7dof" xmlns:drake="http://drake.mit.edu">
  <material name="denso_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="denso_grey"><color rgba="0.45 0.47 0.50 1"/></material>
  <material name="sensor_blue"><color rgba="0.20 0.40 0.80 1"/></material>
  <material name="tool_orange"><color rgba="0.95 0.55 0.10 1"/></material>

  <!-- Base: welded to the world by kernel_drake.arm.load_arm. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.04"/>
      <mass value="10.0"/>
      <inertia ixx="0.0145" ixy="0" ixz="0" iyy="0.0145" iyz="0" izz="0.0245"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04"/>
      <geometry><cylinder radius="0.07" length="0.08"/></geometry>
      <material name="denso_grey"/>
    </visual>
  </link>

  <!-- Link 1: column, base to joint 2 (h1 = 0.1 m). Cylinder m 5.0 kg, r 0.06, l 0.10 along z. -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="5.0"/>
      <inertia ixx="0.008667" ixy="0" ixz="0" iyy="0.008667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><cylinder radius="0.06" length="0.10"/></geometry>
      <material name="denso_white"/>
    </visual>
  </link>

  <!-- Link 2: upper arm, joint 2 to joint 3 (h2 = 0.255 m). Cylinder m 4.0, r 0.045, l 0.255 along z. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.1275"/>
      <mass value="4.0"/>
      <inertia ixx="0.0237" ixy="0" ixz="0" iyy="0.0237" iyz="0" izz="0.00405"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1275"/>
      <geometry><cylinder radius="0.045" length="0.255"/></geometry>
      <material name="denso_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="denso_grey"/>
    </visual>
  </link>

  <!-- Link 3: elbow, joint 3 to joint 4 (h3 = 0.085 m). Cylinder m 2.0, r 0.045, l 0.085 along z. -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.0425"/>
      <mass value="2.0"/>
      <inertia ixx="0.002217" ixy="0" ixz="0" iyy="0.002217" iyz="0" izz="0.002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0425"/>
      <geometry><cylinder radius="0.045" length="0.085"/></geometry>
      <material name="denso_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="denso_grey"/>
    </visual>
  </link>

  <!-- Link 4: forearm (roll), joint 4 to joint 5 (d4 = 0.285 m). Cylinder m 2.5, r 0.035, l 0.285 along x. -->
  <link name="link4">
    <inertial>
      <origin xyz="0.1425 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.001531" ixy="0" ixz="0" iyy="0.017687" iyz="0" izz="0.017687"/>
    </inertial>
    <visual>
      <origin xyz="0.1425 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.035" length="0.285"/></geometry>
      <material name="denso_white"/>
    </visual>
  </link>

  <!-- Link 5: wrist pitch, joint 5 to joint 6 (d6 = 0.01 m). Cylinder m 0.8, r 0.03, l 0.06 along y. -->
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00042" ixy="0" ixz="0" iyy="0.00036" iyz="0" izz="0.00042"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
      <material name="denso_grey"/>
    </visual>
  </link>

  <!-- Link 6: wrist roll flange, at joint 6. Cylinder m 0.3, r 0.03, l 0.03 along x. -->
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000135" ixy="0" ixz="0" iyy="0.00009" iyz="0" izz="0.00009"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="denso_white"/>
    </visual>
  </link>

  <!-- Outboard side of the 6-axis force/torque sensor with the stator of the added joint 7.
       Cylinder m 0.4, r 0.03, l 0.04 along y. -->
  <link name="ft_sensor_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000143" ixy="0" ixz="0" iyy="0.00018" iyz="0" izz="0.000143"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.032" length="0.045"/></geometry>
      <material name="sensor_blue"/>
    </visual>
  </link>

  <!-- Link 7: the added link, joint 7 to the tool point (p = 0.1 m). Cylinder m 0.3, r 0.02, l 0.10 along x. -->
  <link name="link7">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00006" ixy="0" ixz="0" iyy="0.00028" iyz="0" izz="0.00028"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.10"/></geometry>
      <material name="tool_orange"/>
    </visual>
    <visual>
      <origin xyz="0.1 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="tool_orange"/>
    </visual>
  </link>

  <!-- Joints: limits are assumed (VS-series class), see models/README.md.
       effort in N*m at the joint, velocity in rad/s, damping in N*m*s/rad (viscous, joint side). -->
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="40" velocity="3.7"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="40" velocity="3.7"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.255"/><axis xyz="0 1 0"/>
    <limit lower="-2.356" upper="2.356" effort="25" velocity="3.7"/>
    <dynamics damping="1.0"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.085"/><axis xyz="1 0 0"/>
    <limit lower="-4.712" upper="4.712" effort="8" velocity="6.0"/>
    <dynamics damping="0.2"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.285 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="8" velocity="6.0"/>
    <dynamics damping="0.2"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.01 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-6.283" upper="6.283" effort="5" velocity="7.5"/>
    <dynamics damping="0.2"/>
  </joint>
  <!-- The 6-axis force/torque sensor between the 6th and the 7th body: Drake reports this weld's
       reaction wrench, which kernel_drake.force_sensor turns into the sensor reading. -->
  <joint name="ft_sensor" type="fixed">
    <parent link="link6"/><child link="ft_sensor_link"/>
    <origin xyz="0 0 0"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="ft_sensor_link"/><child link="link7"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="5" velocity="6.0"/>
    <dynamics damping="0.2"/>
  </joint>

  <!-- The tool point, p = 0.1 m along the last link from joint 7. -->
  <frame name="tool" link="link7" xyz="0.1 0 0" rpy="0 0 0"/>

  <!-- Drives: gear ratio and rotor inertia (kg*m^2, motor side); Drake adds
       rotor_inertia * gear_ratio^2 to the mass matrix diagonal. Values: models/README.md. -->
  <transmission name="drive1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1"><drake:rotor_inertia value="2.6e-5"/><drake:gear_ratio value="120"/></actuator>
  </transmission>
  <transmission name="drive2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2"><drake:rotor_inertia value="2.6e-5"/><drake:gear_ratio value="120"/></actuator>
  </transmission>
  <transmission name="drive3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor3"><drake:rotor_inertia value="6.6e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor4"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor5"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor6"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="80"/></actuator>
  </transmission>
  <transmission name="drive7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor7"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
</robot>

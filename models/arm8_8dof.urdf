<?xml version="1.0"?>
<!--
  arm8_8dof: an 8-joint serial revolute arm of our own design, the second model of kernel_drake
  (n - 6 = 2 kernel parameters). Not a real product: see models/README.md for the joint table and
  the source of every number.
  Zero configuration: base x forward, z up; upper arm vertical, forearm along +x.
  Axes z y z y x y x | ft_sensor weld | z: a 7-axis "SRS" arm (spherical shoulder: the axes of
  joints 1-3 meet at one point; elbow; spherical wrist: the axes of joints 5-7 meet at the origin
  of link6), plus an added tool joint (joint 8) beyond a 6-axis F/T sensor.
  Inertias are those of solid cylinders of the stated mass, radius and length about their centre:
  about the cylinder axis m r^2 / 2, about a perpendicular axis m (3 r^2 + l^2) / 12.
-->
<robot name="arm8_8dof" xmlns:drake="http://drake.mit.edu">
  <material name="white"><color rgba="0.90 0.91 0.92 1"/></material>
  <material name="grey"><color rgba="0.40 0.42 0.46 1"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.80 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.10 1"/></material>

  <!-- Base: welded to the world by kernel_drake.arm. Cylinder m 12 kg, r 0.08, l 0.1 along z. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.05"/>
      <mass value="12"/>
      <inertia ixx="0.0292" ixy="0" ixz="0" iyy="0.0292" iyz="0" izz="0.0384"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Link 1: shoulder column, joint 1 to joint 2 (0.18 m). Cylinder m 4.5 kg, r 0.065, l 0.18 along z. -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.09"/>
      <mass value="4.5"/>
      <inertia ixx="0.0169031" ixy="0" ixz="0" iyy="0.0169031" iyz="0" izz="0.00950625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.18"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- Link 2: upper arm, lower half, joint 2 to joint 3 (0.16 m). Cylinder m 3.5 kg, r 0.055, l 0.16 along z. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.08"/>
      <mass value="3.5"/>
      <inertia ixx="0.0101135" ixy="0" ixz="0" iyy="0.0101135" iyz="0" izz="0.00529375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.16"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.065" length="0.14"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Link 3: upper arm, upper half (rolls about its own axis), joint 3 to joint 4 (0.16 m). Cylinder m 3 kg, r 0.05, l 0.16 along z. -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.08"/>
      <mass value="3"/>
      <inertia ixx="0.008275" ixy="0" ixz="0" iyy="0.008275" iyz="0" izz="0.00375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.16"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- Link 4: elbow, joint 4 to joint 5 (elbow offset 0.07 m). Cylinder m 1.5 kg, r 0.05, l 0.07 along z. -->
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.035"/>
      <mass value="1.5"/>
      <inertia ixx="0.00155" ixy="0" ixz="0" iyy="0.00155" iyz="0" izz="0.001875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.07"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Link 5: forearm (rolls about x), joint 5 to joint 6 (0.28 m). Cylinder m 2.2 kg, r 0.04, l 0.28 along x. -->
  <link name="link5">
    <inertial>
      <origin xyz="0.14 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.00176" ixy="0" ixz="0" iyy="0.0152533" iyz="0" izz="0.0152533"/>
    </inertial>
    <visual>
      <origin xyz="0.14 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.04" length="0.28"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- Link 6: wrist pitch, joint 6 to joint 7 (0.05 m). Cylinder m 0.8 kg, r 0.035, l 0.05 along x. -->
  <link name="link6">
    <inertial>
      <origin xyz="0.025 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00049" ixy="0" ixz="0" iyy="0.000411667" iyz="0" izz="0.000411667"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Link 7: wrist roll flange, joint 7 to the sensor face (0.03 m). Cylinder m 0.4 kg, r 0.035, l 0.03 along x. -->
  <link name="link7">
    <inertial>
      <origin xyz="0.015 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000245" ixy="0" ixz="0" iyy="0.0001525" iyz="0" izz="0.0001525"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- Outboard side of the force/torque sensor with the stator of joint 8, sensor face to joint 8 (0.04 m). Cylinder m 0.35 kg, r 0.035, l 0.04 along x. -->
  <link name="ft_sensor_link">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000214375" ixy="0" ixz="0" iyy="0.000153854" iyz="0" izz="0.000153854"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <!-- Link 8: the tool link, joint 8 to the tool point (0.10 m). Cylinder m 0.3 kg, r 0.02, l 0.1 along x. -->
  <link name="link8">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="6e-05" ixy="0" ixz="0" iyy="0.00028" iyz="0" izz="0.00028"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.1"/></geometry>
      <material name="orange"/>
    </visual>
    <visual>
      <origin xyz="0.1 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <!-- Joints: limits are assumed, see models/README.md.
       effort in N*m at the joint, velocity in rad/s, damping in N*m*s/rad (viscous, joint side). -->
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100" velocity="2.6"/>
    <dynamics damping="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.18"/><axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="100" velocity="2.6"/>
    <dynamics damping="1"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.16"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="45" velocity="3.1"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.16"/><axis xyz="0 1 0"/>
    <limit lower="-2.356" upper="2.356" effort="45" velocity="3.1"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.07"/><axis xyz="1 0 0"/>
    <limit lower="-4.712" upper="4.712" effort="20" velocity="3.1"/>
    <dynamics damping="0.2"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.28 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="20" velocity="3.1"/>
    <dynamics damping="0.2"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0.05 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-4.712" upper="4.712" effort="10" velocity="3.1"/>
    <dynamics damping="0.2"/>
  </joint>
  <!-- The 6-axis force/torque sensor between the 7th and the 8th body (the flange face of link 7):
       Drake reports this weld's reaction wrench, which kernel_drake.force_sensor turns into the
       sensor reading. -->
  <joint name="ft_sensor" type="fixed">
    <parent link="link7"/><child link="ft_sensor_link"/>
    <origin xyz="0.03 0 0"/>
  </joint>
  <joint name="joint8" type="revolute">
    <parent link="ft_sensor_link"/><child link="link8"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="8" velocity="3.9"/>
    <dynamics damping="0.2"/>
  </joint>

  <!-- The tool point, 0.1 m along the last link from joint 8. -->
  <frame name="tool" link="link8" xyz="0.1 0 0" rpy="0 0 0"/>

  <!-- Drives: gear ratio and rotor inertia (kg*m^2, motor side); Drake adds
       rotor_inertia * gear_ratio^2 to the mass matrix diagonal. Values: models/README.md. -->
  <transmission name="drive1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1"><drake:rotor_inertia value="4.9e-5"/><drake:gear_ratio value="120"/></actuator>
  </transmission>
  <transmission name="drive2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2"><drake:rotor_inertia value="4.9e-5"/><drake:gear_ratio value="120"/></actuator>
  </transmission>
  <transmission name="drive3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor3"><drake:rotor_inertia value="2.6e-5"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor4"><drake:rotor_inertia value="2.6e-5"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor5"><drake:rotor_inertia value="6.6e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor6"><drake:rotor_inertia value="6.6e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor7"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="100"/></actuator>
  </transmission>
  <transmission name="drive8">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint8"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor8"><drake:rotor_inertia value="4.0e-6"/><drake:gear_ratio value="80"/></actuator>
  </transmission>
</robot>

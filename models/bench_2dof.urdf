<?xml version="1.0"?>
<!--
  The 2-DOF test bench of paper 000 (Fujimoto et al., Fig. 5 and Table I).

  world ──lift (prismatic, world +z)──▶ carriage ──pitch (revolute, +y)──▶ beam ──fixed──▶ rotor1 (x = −l)
                                                                                └─fixed──▶ rotor2 (x = +l)
  The lift coordinate is the height of the beam pivot, which is also the height of both rotor
  hubs (they sit on the beam's axis), so z = lift coordinate above a floor at 0.

  Masses and inertias are chosen so that the moving mass is m = 7.0 kg and the inertia about the
  pitch axis is J = 2.34 kg·m² (Table I):
    m = 2.0 (carriage) + 3.0 (beam) + 2 × 1.0 (rotors) = 7.0 kg
    J = 1.5362 (beam iyy) + 2 × (1.0 × 0.63² + 0.005) = 2.34 kg·m²
  Joint damping from Table I: c = 1.0 mN·s/m on lift, D = 0.1 µN·m·s/rad on pitch.
  Each rotor link's origin is its hub; its +z axis is the thrust axis. Rotor, motor and propeller
  constants live in the sidecar bench_2dof.toml, keyed by link name.
-->
<robot name="bench_2dof">
  <link name="world">
    <visual>
      <origin xyz="0 -0.25 0.6" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 1.2"/></geometry>
    </visual>
  </link>

  <joint name="lift" type="prismatic">
    <parent link="world"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.02" upper="1.5" effort="1000" velocity="10"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>

  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.17 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.1 0.12"/></geometry>
    </visual>
  </link>

  <joint name="pitch" type="revolute">
    <parent link="carriage"/>
    <child link="beam"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="1000" velocity="10"/>
    <dynamics damping="1e-7" friction="0"/>
  </joint>

  <link name="beam">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="1.5362" iyz="0" izz="1.54"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.40 0.06 0.04"/></geometry>
    </visual>
  </link>

  <joint name="rotor1_mount" type="fixed">
    <parent link="beam"/>
    <child link="rotor1"/>
    <origin xyz="-0.63 0 0" rpy="0 0 0"/>
  </joint>

  <link name="rotor1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.34" length="0.008"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </visual>
  </link>

  <joint name="rotor2_mount" type="fixed">
    <parent link="beam"/>
    <child link="rotor2"/>
    <origin xyz="0.63 0 0" rpy="0 0 0"/>
  </joint>

  <link name="rotor2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.34" length="0.008"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </visual>
  </link>
</robot>

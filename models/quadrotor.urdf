<?xml version="1.0"?>
<!--
  A 2.0 kg X-configuration quadrotor with 12-inch two-blade propellers: the class of a 500 mm
  wheelbase frame (DJI F450/F550, Holybro S500) with T-Motor MN3508 KV580 motors, 30 A ESCs and
  a 4S 5.2 Ah pack. Arms at 45° of x, rotor hubs 0.25 m from the centre, 3 cm above the body's
  centre; the receiver coil's mount 4 cm below it. Constants that URDF cannot hold (propeller,
  motor, ESC, ground effect) are in quadrotor.toml, keyed by link name.

  Masses: body (frame, battery, electronics) 1.6 kg + 4 × 0.1 kg (motor and propeller) = 2.0 kg.
  Collision shape: one 0.66 m × 0.66 m × 0.07 m box over the body and the propeller discs (for
  contacts between vehicles and with the world). The rotors are fixed to the body; dronecoil lumps them into one rigid body (exact mass
  properties), so the vehicle is a single free body in rapier.
  Visuals: boxes for the frame, a translucent disc per rotor (the disc the ground effect sees)
  and a two-blade propeller mesh (meshes/propeller_ccw.stl or _cw.stl by the rotor's spin, unit
  radius scaled to R = 0.1524 m; made by meshes/make_propeller.py).
  Rotor numbering (seen from above): 1 front-left (+x, +y), 2 rear-left (−x, +y),
  3 rear-right (−x, −y), 4 front-right (+x, −y); spins alternate.
-->
<robot name="quadrotor">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.0120" ixy="0" ixz="0" iyy="0.0120" iyz="0" izz="0.0200"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.16 0.05"/></geometry>
    </visual>
    <collision>
      <!-- One box over the body and the propeller discs: cheap for contacts between vehicles. -->
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.66 0.66 0.07"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0.7853981633974483"/>
      <geometry><box size="0.50 0.025 0.015"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 -0.7853981633974483"/>
      <geometry><box size="0.50 0.025 0.015"/></geometry>
    </visual>
  </link>

  <joint name="rotor1_mount" type="fixed">
    <parent link="base"/><child link="rotor1"/>
    <origin xyz="0.1767767 0.1767767 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor1">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1.5e-4"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.1524" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 0.0"/><geometry><mesh filename="meshes/propeller_ccw.stl" scale="0.1524 0.1524 0.1524"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.021" length="0.025"/></geometry></visual>
  </link>

  <joint name="rotor2_mount" type="fixed">
    <parent link="base"/><child link="rotor2"/>
    <origin xyz="-0.1767767 0.1767767 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor2">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1.5e-4"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.1524" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 0.5"/><geometry><mesh filename="meshes/propeller_cw.stl" scale="0.1524 0.1524 0.1524"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.021" length="0.025"/></geometry></visual>
  </link>

  <joint name="rotor3_mount" type="fixed">
    <parent link="base"/><child link="rotor3"/>
    <origin xyz="-0.1767767 -0.1767767 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor3">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1.5e-4"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.1524" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 1.0"/><geometry><mesh filename="meshes/propeller_ccw.stl" scale="0.1524 0.1524 0.1524"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.021" length="0.025"/></geometry></visual>
  </link>

  <joint name="rotor4_mount" type="fixed">
    <parent link="base"/><child link="rotor4"/>
    <origin xyz="0.1767767 -0.1767767 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor4">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1.5e-4"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.1524" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 1.5"/><geometry><mesh filename="meshes/propeller_cw.stl" scale="0.1524 0.1524 0.1524"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.021" length="0.025"/></geometry></visual>
  </link>

  <joint name="receiver_mount" type="fixed">
    <parent link="base"/><child link="receiver"/>
    <origin xyz="0 0 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="receiver"/>
</robot>

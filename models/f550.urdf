<?xml version="1.0"?>
<!--
  The DJI F550 Flame Wheel hexarotor of paper 001 (vehicle MR8: Table 4, propellers 4 = DJI 1045,
  10 × 4.5 in; DJI 2212 920 KV motors, Opto 30 A ESCs; a Tattu 4S 9 Ah pack of 0.810 kg).
  Take-off weight: W_0 = 18.86 N (paper 001, Table 4) plus the pack, 26.806 N = 2.7325 kg.
  Geometry: DJI's 550 mm diagonal wheelbase, so the hubs sit 0.275 m from the centre, 60° apart,
  the front (+x) between rotors 1 and 6; hubs 3 cm above the body's centre, the receiver coil's
  mount 4 cm below it. Masses: body (frame, pack, electronics) 2.3125 kg + 6 × 0.07 kg (a 2212
  motor of 56 g with a 13 g propeller) = 2.7325 kg. The rotors are fixed to the body and lumped
  into one rigid body. Collision shape: one 0.82 m × 0.82 m × 0.07 m box over the body and the
  propeller discs. Constants that URDF cannot hold are in f550.toml, keyed by link name.
  Visuals: boxes for the frame, a translucent disc per rotor and the two-blade propeller mesh of
  quadrotor.urdf scaled to R = 0.127 m (its 12x3.8 planform and twist stand in for the 1045's).
  Rotor numbering (seen from above): k = 1…6 at 30° + 60°·(k − 1) from +x; spins alternate.
-->
<robot name="f550">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.3125"/>
      <inertia ixx="0.0090" ixy="0" ixz="0" iyy="0.0090" iyz="0" izz="0.0154"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.20 0.20 0.08"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.119078 0.068750 0.015" rpy="0 0 0.523599"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.000000 0.137500 0.015" rpy="0 0 1.570796"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="-0.119078 0.068750 0.015" rpy="0 0 2.617994"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="-0.119078 -0.068750 0.015" rpy="0 0 3.665191"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="-0.000000 -0.137500 0.015" rpy="0 0 4.712389"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.119078 -0.068750 0.015" rpy="0 0 5.759587"/>
      <geometry><box size="0.275 0.03 0.02"/></geometry>
    </visual>
    <collision>
      <!-- One box over the body and the propeller discs: cheap for contacts between vehicles. -->
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.82 0.82 0.07"/></geometry>
    </collision>
  </link>

  <joint name="rotor1_mount" type="fixed">
    <parent link="base"/><child link="rotor1"/>
    <origin xyz="0.238157 0.137500 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor1">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 0.0"/><geometry><mesh filename="meshes/propeller_ccw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>
  <joint name="rotor2_mount" type="fixed">
    <parent link="base"/><child link="rotor2"/>
    <origin xyz="0.000000 0.275000 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor2">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 0.4"/><geometry><mesh filename="meshes/propeller_cw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>
  <joint name="rotor3_mount" type="fixed">
    <parent link="base"/><child link="rotor3"/>
    <origin xyz="-0.238157 0.137500 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor3">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 0.8"/><geometry><mesh filename="meshes/propeller_ccw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>
  <joint name="rotor4_mount" type="fixed">
    <parent link="base"/><child link="rotor4"/>
    <origin xyz="-0.238157 -0.137500 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor4">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 1.2"/><geometry><mesh filename="meshes/propeller_cw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>
  <joint name="rotor5_mount" type="fixed">
    <parent link="base"/><child link="rotor5"/>
    <origin xyz="-0.000000 -0.275000 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor5">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 1.6"/><geometry><mesh filename="meshes/propeller_ccw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>
  <joint name="rotor6_mount" type="fixed">
    <parent link="base"/><child link="rotor6"/>
    <origin xyz="0.238157 -0.137500 0.03" rpy="0 0 0"/>
  </joint>
  <link name="rotor6">
    <inertial><mass value="0.07"/><inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="5e-5"/></inertial>
    <visual><origin xyz="0 0 0.012" rpy="0 0 0"/><geometry><cylinder radius="0.127" length="0.004"/></geometry></visual>
    <visual><origin xyz="0 0 0.016" rpy="0 0 2.0"/><geometry><mesh filename="meshes/propeller_cw.stl" scale="0.127 0.127 0.127"/></geometry></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.014" length="0.025"/></geometry></visual>
  </link>

  <joint name="receiver_mount" type="fixed">
    <parent link="base"/><child link="receiver"/>
    <origin xyz="0 0 -0.04" rpy="0 0 0"/>
  </joint>
  <link name="receiver"/>
</robot>

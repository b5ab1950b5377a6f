<?xml version="1.0"?>
<!-- Knife-type tool device (T-RO 2013 §III-B): one rigid body and three steel spheres.
     Contact-sphere centres are the spec §5.3 placeholders [assumed], renumbered so that the
     thumb, index and middle hold contact_1..3 at the nominal pose: contact_1 (0.040, -0.015, 0),
     contact_2 (-0.030, -0.015, 0.010), contact_3 (0, 0.025, 0) m in the tool frame (spec C2, C3, C1). -->
<robot name="knife">
  <material name="handle"><color rgba="0.45 0.30 0.15 1"/></material>
  <material name="blade"><color rgba="0.75 0.78 0.82 1"/></material>
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="knife">
    <inertial><origin xyz="0.0 0 0"/><mass value="0.030"/>
      <inertia ixx="2e-6" ixy="0" ixz="0" iyy="4e-5" iyz="0" izz="4e-5"/></inertial>
    <visual><origin xyz="-0.02 0 -0.008"/><geometry><box size="0.10 0.018 0.012"/></geometry><material name="handle"/></visual>
    <visual><origin xyz="0.065 0 -0.008"/><geometry><box size="0.07 0.004 0.016"/></geometry><material name="blade"/></visual>
    <visual><origin xyz="0.005 0.005 -0.0"/><geometry><box size="0.075 0.045 0.003"/></geometry><material name="handle"/></visual>
  </link>
  <link name="contact_1">
    <inertial><mass value="0.002"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <link name="contact_2">
    <inertial><mass value="0.002"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <link name="contact_3">
    <inertial><mass value="0.002"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="contact_1_fix" type="fixed"><parent link="knife"/><child link="contact_1"/><origin xyz="0.040 -0.015 0"/></joint>
  <joint name="contact_2_fix" type="fixed"><parent link="knife"/><child link="contact_2"/><origin xyz="-0.030 -0.015 0.010"/></joint>
  <joint name="contact_3_fix" type="fixed"><parent link="knife"/><child link="contact_3"/><origin xyz="0 0.025 0"/></joint>
</robot>

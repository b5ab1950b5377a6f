<?xml version="1.0"?>
<!-- Tweezers-type tool device (T-RO 2013 §IV): two arms joined by one hinge (axis e = z_tool at the
     rear end, the tool frame's origin). Arm 2 (link "tweezers") carries the tool frame and contacts
     C2, C3; arm 1 rotates by theta and carries C1 (spec §4). Dimensions are spec §5.3 placeholders
     [assumed]: arm length 0.12 m, C1 at 0.06 m on arm 1, C2 and C3 at 0.07 and 0.03 m on arm 2 (spec order swapped so that
     the index holds contact_2 at the nominal pose);
     the spheres sit 8 mm outside the arms [assumed]. -->
<robot name="tweezers">
  <material name="arm"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="tweezers">
    <inertial><origin xyz="0.06 0 0"/><mass value="0.012"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/></inertial>
    <visual><origin xyz="0.06 -0.002 0"/><geometry><box size="0.12 0.004 0.008"/></geometry><material name="arm"/></visual>
  </link>
  <link name="arm1">
    <inertial><origin xyz="0.06 0 0"/><mass value="0.012"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/></inertial>
    <visual><origin xyz="0.06 0.002 0"/><geometry><box size="0.12 0.004 0.008"/></geometry><material name="arm"/></visual>
  </link>
  <joint name="hinge" type="revolute"><parent link="tweezers"/><child link="arm1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.6" effort="1" velocity="10"/><dynamics damping="0.0002"/></joint>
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
  <joint name="contact_1_fix" type="fixed"><parent link="arm1"/><child link="contact_1"/><origin xyz="0.06 0.008 0"/></joint>
  <joint name="contact_2_fix" type="fixed"><parent link="tweezers"/><child link="contact_2"/><origin xyz="0.07 -0.008 0"/></joint>
  <joint name="contact_3_fix" type="fixed"><parent link="tweezers"/><child link="contact_3"/><origin xyz="0.03 -0.008 0"/></joint>
</robot>

<?xml version="1.0"?>
<!-- Test fixture for `hiro place`: a rigid stylus (a pen along x) with three contact spheres on
     short stalks and no [pose] in its sidecar; the pose is for `hiro place` to find. -->
<robot name="stylus">
  <material name="body"><color rgba="0.2 0.3 0.6 1"/></material>
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="stylus">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.020"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="2.5e-5" iyz="0" izz="2.5e-5"/></inertial>
    <visual><origin xyz="0.01 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.12"/></geometry><material name="body"/></visual>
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
  <joint name="contact_1_fix" type="fixed"><parent link="stylus"/><child link="contact_1"/><origin xyz="0.045 -0.010 0.004"/></joint>
  <joint name="contact_2_fix" type="fixed"><parent link="stylus"/><child link="contact_2"/><origin xyz="-0.020 -0.016 0.008"/></joint>
  <joint name="contact_3_fix" type="fixed"><parent link="stylus"/><child link="contact_3"/><origin xyz="0.010 0.022 -0.004"/></joint>
</robot>

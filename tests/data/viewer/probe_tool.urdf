<?xml version="1.0"?>
<!-- Test fixture for the viewer: a rigid probe with every URDF shape type (box, cylinder,
     sphere, mesh) and three contact spheres contact_1..3. Not a real device. -->
<robot name="probe">
  <material name="wood"><color rgba="0.55 0.40 0.25 1"/></material>
  <material name="steel"><color rgba="0.70 0.70 0.72 1"/></material>
  <link name="probe">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><box size="0.06 0.02 0.01"/></geometry><material name="wood"/></visual>
  </link>
  <link name="shaft">
    <inertial><mass value="0.005"/><inertia ixx="1e-8" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <visual><origin xyz="0.03 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.003" length="0.06"/></geometry><material name="steel"/></visual>
  </link>
  <link name="tip">
    <inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><mesh filename="tip.stl" scale="0.01 0.01 0.01"/></geometry><material name="steel"/></visual>
  </link>
  <link name="contact_1">
    <inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <link name="contact_2">
    <inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <link name="contact_3">
    <inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="shaft_fix" type="fixed"><parent link="probe"/><child link="shaft"/><origin xyz="0.03 0 0"/></joint>
  <joint name="tip_fix" type="fixed"><parent link="shaft"/><child link="tip"/><origin xyz="0.06 0 0"/></joint>
  <joint name="contact_1_fix" type="fixed"><parent link="probe"/><child link="contact_1"/><origin xyz="0 0.025 0"/></joint>
  <joint name="contact_2_fix" type="fixed"><parent link="probe"/><child link="contact_2"/><origin xyz="0.040 -0.015 0"/></joint>
  <joint name="contact_3_fix" type="fixed"><parent link="probe"/><child link="contact_3"/><origin xyz="-0.030 -0.015 0.010"/></joint>
</robot>

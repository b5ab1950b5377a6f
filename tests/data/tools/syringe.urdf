<?xml version="1.0"?>
<robot name="syringe">
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="syringe"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.05 0.01 0.01"/></geometry></visual></link>
  <link name="moving"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.04 0.008 0.008"/></geometry></visual></link>
  <joint name="plunger" type="prismatic"><parent link="syringe"/><child link="moving"/><origin xyz="-0.017448 0.007610 0.001677"/><axis xyz="1 0 0"/><limit lower="-0.02" upper="0.02" effort="1" velocity="1"/></joint>
  <link name="contact_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_1_fix" type="fixed"><parent link="moving"/><child link="contact_1"/><origin xyz="-0.037512 -0.028390 0.001916"/></joint>
  <link name="contact_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_2_fix" type="fixed"><parent link="syringe"/><child link="contact_2"/><origin xyz="0.060064 0.036000 -0.000238"/></joint>
  <link name="contact_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_3_fix" type="fixed"><parent link="syringe"/><child link="contact_3"/><origin xyz="0.045320 0.012000 0.018377"/></joint>
</robot>

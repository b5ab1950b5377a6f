<?xml version="1.0"?>
<robot name="chain_k4">
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="link0"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link1"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link2"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link3"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link4"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="link0"/><child link="link1"/><origin xyz="-0.000055 0.006912 0.008332"/><axis xyz="0.196742 0.317219 -0.927720"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.055384 0.010523 0.000716"/><axis xyz="0.713860 -0.607043 0.349146"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="-0.001116 -0.028840 -0.003635"/><axis xyz="-0.287681 -0.767935 -0.572289"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0.010024 -0.011653 -0.001339"/><axis xyz="-0.861656 0.487478 -0.141117"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <link name="contact_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_1_fix" type="fixed"><parent link="link0"/><child link="contact_1"/><origin xyz="-0.054961 -0.020779 0.003593"/></joint>
  <link name="contact_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_2_fix" type="fixed"><parent link="link1"/><child link="contact_2"/><origin xyz="0.060119 0.029088 -0.008571"/></joint>
  <link name="contact_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_3_fix" type="fixed"><parent link="link2"/><child link="contact_3"/><origin xyz="-0.010008 -0.005434 0.009329"/></joint>
  <link name="contact_4"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_4_fix" type="fixed"><parent link="link4"/><child link="contact_4"/><origin xyz="-0.005790 0.011058 -0.013846"/></joint>
  <link name="contact_5"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_5_fix" type="fixed"><parent link="link3"/><child link="contact_5"/><origin xyz="0.013880 -0.024595 -0.000098"/></joint>
</robot>

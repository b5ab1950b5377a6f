<?xml version="1.0"?>
<robot name="chain_k3">
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="link0"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link1"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link2"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link3"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="link0"/><child link="link1"/><origin xyz="0.010715 -0.002612 0.003350"/><axis xyz="0.992154 0.067414 -0.105286"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.039706 0.024802 0.004857"/><axis xyz="-0.219732 -0.521855 -0.824248"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="-0.004206 -0.029117 -0.003593"/><axis xyz="-0.587884 0.724993 -0.358857"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <link name="contact_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_1_fix" type="fixed"><parent link="link0"/><child link="contact_1"/><origin xyz="-0.054961 -0.020779 0.003593"/></joint>
  <link name="contact_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_2_fix" type="fixed"><parent link="link1"/><child link="contact_2"/><origin xyz="0.049349 0.038612 -0.003588"/></joint>
  <link name="contact_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_3_fix" type="fixed"><parent link="link2"/><child link="contact_3"/><origin xyz="-0.005101 -0.010189 0.010170"/></joint>
  <link name="contact_4"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_4_fix" type="fixed"><parent link="link3"/><child link="contact_4"/><origin xyz="0.012231 -0.005072 -0.014385"/></joint>
  <link name="contact_5"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_5_fix" type="fixed"><parent link="link3"/><child link="contact_5"/><origin xyz="0.021877 -0.029072 0.000702"/></joint>
</robot>

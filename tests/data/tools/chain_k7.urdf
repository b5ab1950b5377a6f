<?xml version="1.0"?>
<robot name="chain_k7">
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="link0"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link1"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link2"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link3"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link4"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link5"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link6"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link7"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="link0"/><child link="link1"/><origin xyz="-0.054956 -0.019584 0.002497"/><axis xyz="-0.178465 -0.962157 0.205925"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.053947 0.025973 -0.005334"/><axis xyz="0.061992 -0.073928 -0.995335"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.053941 0.022972 0.009938"/><axis xyz="-0.974810 -0.087767 0.205042"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="-0.010094 -0.015401 0.012704"/><axis xyz="-0.814748 -0.254388 -0.521030"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0.008226 -0.016702 -0.014905"/><axis xyz="-0.518673 0.680310 -0.517838"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0.010163 -0.014635 -0.016501"/><axis xyz="-0.030678 0.834259 -0.550519"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j7" type="revolute"><parent link="link6"/><child link="link7"/><origin xyz="-0.004172 -0.014470 0.001092"/><axis xyz="-0.658808 0.651507 0.376179"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <link name="contact_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_1_fix" type="fixed"><parent link="link0"/><child link="contact_1"/><origin xyz="-0.054961 -0.020779 0.003593"/></joint>
  <link name="contact_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_2_fix" type="fixed"><parent link="link2"/><child link="contact_2"/><origin xyz="0.061072 0.029611 0.002599"/></joint>
  <link name="contact_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_3_fix" type="fixed"><parent link="link3"/><child link="contact_3"/><origin xyz="-0.007612 -0.017361 0.011277"/></joint>
  <link name="contact_4"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_4_fix" type="fixed"><parent link="link5"/><child link="contact_4"/><origin xyz="0.007382 -0.009258 -0.014671"/></joint>
  <link name="contact_5"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_5_fix" type="fixed"><parent link="link7"/><child link="contact_5"/><origin xyz="0.011037 -0.004153 0.015826"/></joint>
</robot>

<?xml version="1.0"?>
<robot name="chain_k6">
  <material name="steel"><color rgba="0.95 0.75 0.10 1"/></material>
  <link name="link0"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link1"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link2"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link3"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link4"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link5"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <link name="link6"><inertial><mass value="0.005"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="link0"/><child link="link1"/><origin xyz="-0.050748 -0.013673 -0.006620"/><axis xyz="-0.015764 0.836558 -0.547651"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.054854 0.028891 0.008599"/><axis xyz="-0.941230 0.093744 0.324496"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0.058573 0.026770 -0.001058"/><axis xyz="-0.671024 -0.726308 0.149011"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="-0.006474 -0.014279 0.004432"/><axis xyz="-0.561336 0.786713 0.256873"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="-0.002885 -0.038191 0.004172"/><axis xyz="0.316890 0.215028 0.923766"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <joint name="j6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0.015036 -0.008349 -0.004558"/><axis xyz="-0.125863 0.892804 -0.432503"/><limit lower="-1.0" upper="1.0" effort="1" velocity="5"/></joint>
  <link name="contact_1"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_1_fix" type="fixed"><parent link="link0"/><child link="contact_1"/><origin xyz="-0.054961 -0.020779 0.003593"/></joint>
  <link name="contact_2"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_2_fix" type="fixed"><parent link="link2"/><child link="contact_2"/><origin xyz="0.055958 0.020782 -0.002218"/></joint>
  <link name="contact_3"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_3_fix" type="fixed"><parent link="link4"/><child link="contact_3"/><origin xyz="-0.010884 -0.015709 0.013023"/></joint>
  <link name="contact_4"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_4_fix" type="fixed"><parent link="link6"/><child link="contact_4"/><origin xyz="-0.009909 0.006830 -0.014739"/></joint>
  <link name="contact_5"><inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial><visual><geometry><sphere radius="0.004"/></geometry><material name="steel"/></visual></link>
  <joint name="contact_5_fix" type="fixed"><parent link="link5"/><child link="contact_5"/><origin xyz="0.014773 -0.025518 -0.004210"/></joint>
</robot>

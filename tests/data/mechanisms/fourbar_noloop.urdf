<?xml version="1.0"?>
<!-- a planar four-bar (crank 0.05, coupler 0.12, rocker 0.10, ground 0.10 m): a user's own mechanism -->
<robot name="fourbar">
  <link name="ground"/>
  <link name="crank"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.004" length="0.05"/></geometry></visual></link>
  <link name="coupler"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="rocker"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="crank_j" type="revolute"><origin xyz="0 0 0"/><parent link="ground"/><child link="crank"/><axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>
  <joint name="coupler_j" type="revolute"><origin xyz="0.05 0 0"/><parent link="crank"/><child link="coupler"/><axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>
  <joint name="rocker_j" type="revolute"><origin xyz="0.10 0 0"/><parent link="ground"/><child link="rocker"/><axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>
</robot>

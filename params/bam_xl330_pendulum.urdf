<?xml version="1.0"?>
<!-- The BAM XL330 servo pendulum (shared/data/bam-xl330/README.md): a 0.49 kg mass 0.10 m from the
     servo axis, position 0 hanging down. The NOMINAL model is the rigid pendulum: no friction, no
     rotor inertia (armature) - what `hiro diagnose` has to find. The mass is a small sphere
     (radius 0.01 m, its own inertia 2/5 m r^2 = 1.96e-5 kg m^2); the arm is taken massless.
     Axis: y, gravity -z. Provenance of every number: params/bam_xl330.toml. -->
<robot name="bam_xl330_pendulum">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="servo" type="continuous">
    <parent link="base"/><child link="pendulum"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="pendulum">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="0.49"/>
      <inertia ixx="1.96e-5" ixy="0" ixz="0" iyy="1.96e-5" iyz="0" izz="1.96e-5"/></inertial>
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.004" length="0.1"/></geometry></visual>
    <visual><origin xyz="0 0 -0.1"/><geometry><sphere radius="0.01"/></geometry></visual>
  </link>
</robot>

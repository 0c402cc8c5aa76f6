<?xml version="1.0"?>
<!--
  arm7.urdf - synthetic 7-DoF serial arm for shri's tests and benchmarks.
  Not a real robot and not from the thesis. Hand-written, deliberately hostile
  to code that silently assumes axis-aligned geometry:
    * revolute axes mix +z, -y, +x and two non-unit, non-axis-aligned axes
      (joint4 "0.3 0.4 -0.866", joint7 "0.6 -0.2 0.77"; the library normalises);
    * every joint origin except joint1 has a non-zero rpy;
    * every massive link has a full inertia tensor about its COM (all products
      non-zero; positive definite; principal moments satisfy the triangle
      inequality), a COM offset in all three coordinates and an inertial
      frame with rpy = 0 (link-frame-aligned tensor) except link3 and tool0,
      whose <inertial><origin> has a non-zero rpy (the tensor is then given in
      that rotated frame);
    * masses 0.5 - 4 kg, segment lengths 0.1 - 0.4 m;
    * fixed joint link7 -> tool0, tool0 has an inertial (fixed-joint merging);
    * fixed joint tool0 -> ee_frame, ee_frame has no <inertial> (massless frame).
  Tensors were built as R diag(p) R^T from chosen principal moments p and
  rotations R, then rounded to 7 decimals (README.md lists the checks).
-->
<robot name="arm7">
  <link name="base_link">
    <inertial>
      <origin xyz="0.01 -0.005 0.06" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0297852" ixy="0.0006005" ixz="-0.0005546" iyy="0.0281352" iyz="0.0004515" izz="0.0220796"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="150" velocity="2.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.004 0.012 0.09" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.020678" ixy="0.0006792" ixz="0.0003198" iyy="0.0187626" iyz="0.002449" izz="0.0085594"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.02 0.22" rpy="0.1 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="150" velocity="2.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.14 -0.01 0.015" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.0065107" ixy="0.0047935" ixz="0.0059071" iyy="0.0289986" iyz="-0.0010513" izz="0.0274907"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0.01" rpy="0 0.2 -0.1"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.5"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.12 0.008 -0.012" rpy="0.3 -0.2 0.5"/>
      <mass value="2.1"/>
      <inertia ixx="0.0046427" ixy="-0.004142" ixz="0.0012242" iyy="0.0143904" iyz="0.0001478" izz="0.0149669"/>
    </inertial>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.25 -0.03 0" rpy="-0.3 0.15 0.4"/>
    <axis xyz="0.3 0.4 -0.866"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2.5"/>
  </joint>

  <link name="link4">
    <inertial>
      <origin xyz="0.015 0.02 0.07" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.0086825" ixy="0.0005441" ixz="-0.0012907" iyy="0.0072599" iyz="0.0018136" izz="0.0035577"/>
    </inertial>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0.02 0.18" rpy="1.5707963267948966 0 0.05"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="30" velocity="3.0"/>
  </joint>

  <link name="link5">
    <inertial>
      <origin xyz="0.05 -0.006 0.03" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0040195" ixy="-0.0000531" ixz="-0.0006079" iyy="0.0036619" iyz="-0.0005968" izz="0.0018186"/>
    </inertial>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.12 0 0.03" rpy="0 -0.25 0.3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.9" upper="1.9" effort="30" velocity="3.0"/>
  </joint>

  <link name="link6">
    <inertial>
      <origin xyz="0.045 0.005 -0.008" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0013079" ixy="-0.0001364" ixz="-0.0002364" iyy="0.002059" iyz="0.0000179" izz="0.0018331"/>
    </inertial>
  </link>

  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.1 0.01 -0.02" rpy="0.2 0.1 -0.15"/>
    <axis xyz="0.6 -0.2 0.77"/>
    <limit lower="-3.0" upper="3.0" effort="15" velocity="3.5"/>
  </joint>

  <link name="link7">
    <inertial>
      <origin xyz="0.02 -0.004 0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0007827" ixy="-0.000033" ixz="-0.0000207" iyy="0.0006987" iyz="0.0000602" izz="0.0005187"/>
    </inertial>
  </link>

  <joint name="tool0_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool0"/>
    <origin xyz="0.05 0 0.1" rpy="0 1.5707963267948966 0"/>
  </joint>

  <link name="tool0">
    <inertial>
      <origin xyz="0.003 -0.002 0.025" rpy="-0.1 0.2 0.3"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004401" ixy="0.0000084" ixz="-0.0000343" iyy="0.0003969" iyz="-0.0000379" izz="0.0002329"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="tool0"/>
    <child link="ee_frame"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.7853981633974483"/>
  </joint>

  <link name="ee_frame"/>
</robot>

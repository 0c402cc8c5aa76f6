<?xml version="1.0"?>
<!--
  rrp.urdf - 3-DoF revolute-revolute-prismatic arm of thesis section 2.4
  (seed/thesis.txt lines 608-613, Figure 2.3 at line 615). Hand-written for shri.

  Parameters (thesis line 610):  m1 = 2 kg, m2 = 1 kg, m3 = 0.2 kg,
                                 L1 = 0.35 m, L2 = 0.32 m.
  Missing in the thesis, chosen per ERRATA.md ch. 2 "Missing data and our choice":
    * joints 1 and 2 revolute in a vertical plane, joint 3 prismatic along link 2;
    * links 1, 2 slender rods, COM at mid-length, I = m L^2 / 12;
    * link 3 = 0.2 m rod coaxial with link 2 whose COM is at L2 + q3 from joint 2
      (prismatic joint origin at L2 along link 2, rod COM at the joint-3 frame
      origin, q3 = 0 there); I3 = m3 (0.2)^2 / 12;
    * gravity 9.81 m/s^2 along world -z (applied by the library, not stored here).
  Plane / axis convention (same in all planar files of this folder):
    the arm moves in the world x-z plane, z up. Revolute axes are "0 -1 0": seen
    in the x-z plane with x to the right and z up (viewer on the -y side looking
    towards +y), a positive angle is counter-clockwise, i.e. it lifts the arm from
    +x towards +z. q = 0: link 1 horizontal along +x, link 2 continuing along +x.
    Link i lies along the +x axis of its own frame.
  Inertia tensors are about the COM in the link frame: iyy (joint axis) = izz =
    m L^2 / 12; ixx = m r^2 / 2 with r = 0.01 m (a thin but not zero-radius rod, so
    the tensor is positive definite; ixx never enters the planar dynamics).
  Limits: revolute +/- pi; prismatic +/- 1.0 m (the section 2.4.1 start
    q3(0) = -0.6 and the widened constraint -0.8 at t = 0 must be inside);
    effort = K_N * tau_M = 30 * [30, 30, 20] (K_N = 30 Nm/A, tau_M in A, see
    ERRATA ch. 2); velocity 10 rad/s and 2 m/s are placeholders (thesis silent).
-->
<robot name="rrp">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="900" velocity="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <!-- m1 L1^2 / 12 = 2 * 0.35^2 / 12 -->
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.020416666666666666" iyz="0" izz="0.020416666666666666"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="900" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <!-- m2 L2^2 / 12 = 1 * 0.32^2 / 12 -->
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.008533333333333334" iyz="0" izz="0.008533333333333334"/>
    </inertial>
  </link>

  <joint name="joint3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="600" velocity="2"/>
  </joint>

  <link name="link3">
    <inertial>
      <!-- rod COM at the joint-3 frame origin: distance L2 + q3 from joint 2 -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <!-- m3 * 0.2^2 / 12 -->
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.0006666666666666666" iyz="0" izz="0.0006666666666666666"/>
    </inertial>
  </link>
</robot>

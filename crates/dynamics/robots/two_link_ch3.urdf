<?xml version="1.0"?>
<!--
  two_link_ch3.urdf - two-link planar arm, vertical plane, thesis section 3.6
  (seed/thesis.txt line 1011 "two revolute joints in the vertical plane";
  parameters at line 1015). Hand-written for shri.

  Thesis (line 1015): m1 = 4 kg, m2 = 2 kg, l1 = 1 m, l2 = 0.5 m,
                      I1 = 0.2 kg m^2, I2 = 0.2 kg m^2.
  Thesis silent -> our choices (README.md of this folder, ERRATA.md ch. 3 has none):
    * I1, I2 are taken as the inertia about the link COM, about an axis parallel
      to the joint axis (iyy here), not about the joint;
    * COM at mid-length: lc1 = 0.5 m, lc2 = 0.25 m;
    * gravity: library value 9.81 m/s^2 along world -z (thesis gives none in ch. 3).
  Closed form (standard planar two-link arm):
    M11 = m1 lc1^2 + I1 + I2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) = 3.525 + 1.0 cos q2
    M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2                          = 0.325 + 0.5 cos q2
    M22 = m2 lc2^2 + I2                                            = 0.325
    G1  = g [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1+q2)],  G2 = g m2 lc2 cos(q1+q2)
  Plane / axis convention: motion in the world x-z plane, z up; revolute axes
    "0 -1 0" so that positive angles are counter-clockwise seen with x right and
    z up (they lift the arm); q = 0 is the arm stretched horizontally along +x.
    Link i lies along +x of its frame; joint 2 at l1 along link 1.
  Tensor: iyy = izz = I_i; ixx = m r^2/2 with r = 0.01 m (never enters the planar
    dynamics; keeps the tensor positive definite and the triangle inequality).
  Limits: +/- pi; effort 50 N m = T_max of section 3.6.1 (line 1017);
    velocity 10 rad/s placeholder (the thesis's k_v = 3 is a controller constraint).
  Extra: massless frame "ee" at the tip of link 2 (l2 along link 2).
-->
<robot name="two_link_ch3">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ee"/>
</robot>

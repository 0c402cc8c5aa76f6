<?xml version="1.0"?>
<!--
  two_link_ch4.urdf - two-link planar arm, vertical plane, thesis section 4.4
  (seed/thesis.txt line 1412). Hand-written for shri.

  Thesis (line 1412): L1 = L2 = 1 m, m1 = m2 = 3 kg, g = 9.81 m/s^2.
  Thesis silent -> our choices (ERRATA.md ch. 4 "Missing: ... inertias"):
    * slender uniform rods, COM at mid-length: lc1 = lc2 = 0.5 m;
    * I1 = I2 = m L^2 / 12 = 0.25 kg m^2 (about the COM, joint-axis direction).
  Closed form:
    M11 = m1 lc1^2 + I1 + I2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) = 5.0 + 3.0 cos q2
    M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2                          = 1.0 + 1.5 cos q2
    M22 = m2 lc2^2 + I2                                            = 1.0
    G1  = g [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1+q2)] = g [4.5 cos q1 + 1.5 cos(q1+q2)]
    G2  = g m2 lc2 cos(q1+q2) = 1.5 g cos(q1+q2)
  Plane / axis convention: motion in the world x-z plane, z up; revolute axes
    "0 -1 0" (positive = counter-clockwise seen with x right, z up = lifts the
    arm); q = 0 is the arm stretched along +x. The thesis's task-space
    coordinates x = [x1, x2] (circle centred at [1, 1]) are the world (x, z) of
    the "ee" frame. The IK elbow branch is the controller's choice, not the URDF's.
  Tensor: iyy = izz = m L^2/12; ixx = m r^2/2, r = 0.01 m (inert in the plane).
  Limits: +/- pi; effort 200 N m and velocity 10 rad/s are placeholders
    (thesis silent; holding torque at q = 0 is 6 g = 58.9 N m).
  Extra: massless frame "ee" at the tip of link 2.
-->
<robot name="two_link_ch4">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200" velocity="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ee"/>
</robot>

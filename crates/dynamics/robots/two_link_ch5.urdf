<?xml version="1.0"?>
<!--
  two_link_ch5.urdf - two-link planar arm, vertical plane, thesis section 5.5
  (seed/thesis.txt line 1674). Hand-written for shri.

  Thesis (line 1674): m1 = m2 = 5 kg, L1 = L2 = 1.5 m, g = 9.81 m/s^2.
  Thesis silent -> our choices:
    * slender uniform rods, COM at mid-length: lc1 = lc2 = 0.75 m;
    * I1 = I2 = m L^2 / 12 = 5 * 1.5^2 / 12 = 0.9375 kg m^2 (about the COM).
  Closed form:
    M11 = m1 lc1^2 + I1 + I2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) = 18.75 + 11.25 cos q2
    M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2                          = 3.75 + 5.625 cos q2
    M22 = m2 lc2^2 + I2                                            = 3.75
    G1  = g [11.25 cos q1 + 3.75 cos(q1+q2)],  G2 = 3.75 g cos(q1+q2)
  Plane / axis convention: motion in the world x-z plane, z up; revolute axes
    "0 -1 0" (positive = counter-clockwise seen with x right, z up = lifts the
    arm); q = 0 is the arm stretched along +x. The thesis's Cartesian X = [x, y]
    is the world (x, z) of the "ee" frame. ERRATA ch. 5: q(0) = [30, 60] deg does
    not map to X0 with L = 1.5; start at the IK of X0 (controller's business).
  Tensor: iyy = izz = m L^2/12; ixx = m r^2/2, r = 0.01 m (inert in the plane).
  Limits: +/- pi; effort 500 N m and velocity 10 rad/s are placeholders
    (thesis silent; holding torque at q = 0 is 15 g = 147 N m).
  Extra: massless frame "ee" at the tip of link 2.
-->
<robot name="two_link_ch5">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="500" velocity="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.75 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.9375" iyz="0" izz="0.9375"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="500" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.75 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.9375" iyz="0" izz="0.9375"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ee"/>
</robot>

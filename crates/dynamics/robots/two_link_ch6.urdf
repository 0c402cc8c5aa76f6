<?xml version="1.0"?>
<!--
  two_link_ch6.urdf - two-link planar arm, vertical plane, thesis section 6.6
  (seed/thesis.txt line 1922 "two revolute joints in the vertical plane";
  model section 6.2, lines 1736-1772). Hand-written for shri.

  The thesis gives no robot parameters. ERRATA.md ch. 6 "Missing: the robot"
  fixes the nominal inertia of the classic two-link example
      M0 = [[v + q01 + 2 q02 cos q2,  q01 + q02 cos q2],
            [q01 + q02 cos q2,        q01            ]],
      v = 13.33, q01 = 8.98, q02 = 8.75 (kg m^2).
  Public simulations of this classic example pair it with
      C0 = [[-q02 qd2 sin q2, -q02 (qd1 + qd2) sin q2], [q02 qd1 sin q2, 0]],
      G0 = [15 g cos q1 + 8.75 g cos(q1 + q2),  8.75 g cos(q1 + q2)]
  (they use g = 9.8; here g is the library's, 9.81 unless overridden).
  C0 is exactly the Christoffel Coriolis matrix of M0, so C0 needs nothing more.

  Derivation (standard planar arm: M11 = m1 lc1^2 + I1 + I2 + m2 (l1^2 + lc2^2 +
  2 l1 lc2 cos q2), M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2, M22 = m2 lc2^2 + I2,
  G1 = g [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1+q2)], G2 = g m2 lc2 cos(q1+q2)):
    cos q2 terms:   m2 l1 lc2              = q02  = 8.75
    M22:            m2 lc2^2 + I2          = q01  = 8.98
    M11 - M22 - 2 (M12 - M22) (const):
                    m1 lc1^2 + I1 + m2 l1^2 = v   = 13.33
    G2 coefficient: m2 lc2                 = 8.75   => with q02: l1 = 1 m
    G1 coefficient: m1 lc1 + m2 l1         = 15     => m1 lc1 = 15 - m2
  Six unknowns (m1, m2, lc1, lc2, I1, I2), five equations. Free choices:
    lc2 = 1.0 m  -> m2 = 8.75 kg,  I2 = 8.98 - 8.75 * 1.0^2 = 0.23 kg m^2
    lc1 = 0.5 m (mid-length of l1 = 1) -> m1 = (15 - 8.75) / 0.5 = 12.5 kg,
                    I1 = 13.33 - 8.75 * 1^2 - 12.5 * 0.5^2 = 1.455 kg m^2
    l2 = 2.0 m (so lc2 = 1.0 is mid-length of link 2; l2 enters only the "ee"
                frame, not the dynamics)
  Physical sanity: masses > 0; lc <= l; I >= 0 and below the largest value a
  mass confined to the link segment can have about its COM (m1 (l1/2)^2 =
  3.125 >= 1.455; m2 lc2^2 = 8.75 >= 0.23): link 1 has its mass pushed
  towards the ends (motor + elbow housing), link 2 concentrated near its middle.
  Resulting closed form: M11 = 22.31 + 17.5 cos q2, M12 = 8.98 + 8.75 cos q2,
  M22 = 8.98 (= M0 exactly); min eigenvalue over q2 ~ 0.90 (= m0, ERRATA).

  Plane / axis convention: motion in the world x-z plane, z up; revolute axes
  "0 -1 0" (positive = counter-clockwise seen with x right, z up = lifts the arm);
  q = 0 is the arm stretched along +x, where G0 = [23.75 g, 8.75 g] > 0.
  Tensor: iyy = izz = I_i; ixx = m r^2/2 with r = 0.01 m (inert in the plane).
  Limits: +/- pi; effort 500 N m and velocity 10 rad/s placeholders (thesis silent).
-->
<robot name="two_link_ch6">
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
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="12.5"/>
      <inertia ixx="0.000625" ixy="0" ixz="0" iyy="1.455" iyz="0" izz="1.455"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="500" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="8.75"/>
      <inertia ixx="0.0004375" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.23"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ee"/>
</robot>

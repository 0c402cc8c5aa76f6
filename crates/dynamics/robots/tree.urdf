<?xml version="1.0"?>
<!--
  tree.urdf - synthetic branched robot (kinematic tree) for shri's tests.
  Not a real robot and not from the thesis. Hand-written. 10 DoF:
    torso_yaw (revolute, +z)                                   base_link -> torso
    mast_pan (revolute, +z), mast_tilt (revolute, 0.2 -1 0.1)  base_link -> mast -> mast_head
    l_shoulder (revolute, -y), l_elbow (revolute, 1 0.2 0),
      l_slide (prismatic, 0.1 0 -1)                            torso -> l_mount -> left arm
    r_shoulder (continuous, 0 1 0), r_elbow (revolute, 0 0 -1),
      r_wrist_1 (revolute, 1 0 0; carries a <mimic> of r_elbow:
      the library treats it as an independent coordinate),
      r_wrist_2 (revolute, 0 1 0)                              torso -> right arm
  Exercised features:
    * several children per link: base_link has torso, mast, imu_frame;
      torso has head, l_mount, r_upper;
    * fixed joint with inertia on the child: torso -> head (head_joint), whose
      <axis xyz="0 0 0"/> is legal for a fixed joint;
    * massless intermediate link on a fixed joint: l_mount (no <inertial>) sits
      between torso and the left shoulder (merged into torso);
    * massless intermediate link between two moving joints: r_wrist_link
      (no <inertial>) between r_wrist_1 and r_wrist_2;
    * a leaf link with no <inertial>: imu_frame;
    * continuous joint (limit without lower/upper), negative axis 0 0 -1,
      non-unit non-axis-aligned axes, prismatic joint, non-zero rpy origins;
    * full inertia tensors (non-zero products, positive definite, triangle
      inequality), COM offsets, masses 0.5 - 3.5 kg.
-->
<robot name="tree">
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.01 0.05" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0397576" ixy="0.0007348" ixz="0.0009129" iyy="0.0361279" iyz="0.0004891" izz="0.0301145"/>
    </inertial>
  </link>

  <!-- ================= torso ================= -->
  <joint name="torso_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="torso"/>
    <origin xyz="0 0 0.12" rpy="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="120" velocity="1.5"/>
  </joint>

  <link name="torso">
    <inertial>
      <origin xyz="0.01 -0.005 0.18" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.034855" ixy="-0.0006715" ixz="-0.0008595" iyy="0.0299086" iyz="0.001936" izz="0.0122364"/>
    </inertial>
  </link>

  <joint name="head_joint" type="fixed">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0.02 0 0.38" rpy="0 0.15 0"/>
    <axis xyz="0 0 0"/>
  </joint>

  <link name="head">
    <inertial>
      <origin xyz="0.03 0.0 0.06" rpy="0.1 0 -0.2"/>
      <mass value="1.1"/>
      <inertia ixx="0.0059421" ixy="0.0000898" ixz="-0.00024" iyy="0.0054518" iyz="0.0001706" izz="0.0049061"/>
    </inertial>
  </link>

  <!-- ================= left arm: revolute, revolute, prismatic ================= -->
  <joint name="l_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="l_mount"/>
    <origin xyz="0 0.2 0.3" rpy="-0.2 0 0"/>
  </joint>

  <link name="l_mount"/>

  <joint name="l_shoulder" type="revolute">
    <parent link="l_mount"/>
    <child link="l_upper"/>
    <origin xyz="0 0.06 0" rpy="0 0 0.3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="60" velocity="2.0"/>
  </joint>

  <link name="l_upper">
    <inertial>
      <origin xyz="0.01 0.015 -0.13" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0115753" ixy="0.0004116" ixz="-0.0018799" iyy="0.0113409" iyz="0.0013128" izz="0.0026838"/>
    </inertial>
  </link>

  <joint name="l_elbow" type="revolute">
    <parent link="l_upper"/>
    <child link="l_forearm"/>
    <origin xyz="0 0.01 -0.28" rpy="0.1 -0.2 0"/>
    <axis xyz="1 0.2 0"/>
    <limit lower="-2.4" upper="0.1" effort="40" velocity="2.5"/>
  </joint>

  <link name="l_forearm">
    <inertial>
      <origin xyz="-0.008 0.004 -0.11" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0071687" ixy="0.0000102" ixz="-0.0002854" iyy="0.0064321" iyz="-0.0014207" izz="0.0015992"/>
    </inertial>
  </link>

  <joint name="l_slide" type="prismatic">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0 0 -0.24" rpy="0 0.1 0.2"/>
    <axis xyz="0.1 0 -1"/>
    <limit lower="-0.05" upper="0.15" effort="100" velocity="0.5"/>
  </joint>

  <link name="l_hand">
    <inertial>
      <origin xyz="0.005 -0.003 -0.04" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008661" ixy="0.0000052" ixz="0.0001042" iyy="0.0007963" iyz="0.0000502" izz="0.0005377"/>
    </inertial>
  </link>

  <!-- ================= right arm: continuous, revolute(0 0 -1), mimic, revolute ================= -->
  <joint name="r_shoulder" type="continuous">
    <parent link="torso"/>
    <child link="r_upper"/>
    <origin xyz="0 -0.26 0.3" rpy="0.2 0 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit effort="60" velocity="2.0"/>
  </joint>

  <link name="r_upper">
    <inertial>
      <origin xyz="0.12 -0.01 0.01" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0034337" ixy="0.0025697" ixz="0.0015968" iyy="0.011002" iyz="-0.0005755" izz="0.0106643"/>
    </inertial>
  </link>

  <joint name="r_elbow" type="revolute">
    <parent link="r_upper"/>
    <child link="r_forearm"/>
    <origin xyz="0.27 0 0" rpy="0 0.3 0.1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.2" upper="2.6" effort="40" velocity="2.5"/>
  </joint>

  <link name="r_forearm">
    <inertial>
      <origin xyz="0.004 0.012 -0.1" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.0069294" ixy="-0.0001559" ixz="0.0005681" iyy="0.0059478" iyz="0.0017215" izz="0.0021228"/>
    </inertial>
  </link>

  <joint name="r_wrist_1" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_wrist_link"/>
    <origin xyz="0 0.01 -0.22" rpy="-0.15 0 0.25"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.8" upper="1.8" effort="15" velocity="3.0"/>
    <mimic joint="r_elbow" multiplier="0.5" offset="0.1"/>
  </joint>

  <link name="r_wrist_link"/>

  <joint name="r_wrist_2" type="revolute">
    <parent link="r_wrist_link"/>
    <child link="r_hand"/>
    <origin xyz="0.0 0 -0.1" rpy="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="15" velocity="3.0"/>
  </joint>

  <link name="r_hand">
    <inertial>
      <origin xyz="0.01 0.002 -0.045" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0010712" ixy="-0.0000039" ixz="-0.0001108" iyy="0.0008871" iyz="0.000068" izz="0.0006417"/>
    </inertial>
  </link>

  <!-- ================= sensor mast (second child of base_link) ================= -->
  <joint name="mast_pan" type="revolute">
    <parent link="base_link"/>
    <child link="mast"/>
    <origin xyz="-0.15 0 0.1" rpy="0 -0.1 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="20" velocity="3.0"/>
  </joint>

  <link name="mast">
    <inertial>
      <origin xyz="0.005 -0.004 0.15" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0044098" ixy="0.0001141" ixz="-0.000523" iyy="0.0042696" iyz="0.0004076" izz="0.0007207"/>
    </inertial>
  </link>

  <joint name="mast_tilt" type="revolute">
    <parent link="mast"/>
    <child link="mast_head"/>
    <origin xyz="0 0 0.32" rpy="0.05 0 0.2"/>
    <axis xyz="0.2 -1 0.1"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="3.0"/>
  </joint>

  <link name="mast_head">
    <inertial>
      <origin xyz="0.04 0.002 0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005832" ixy="0.000003" ixz="-0.0000532" iyy="0.0004958" iyz="-0.000024" izz="0.0004211"/>
    </inertial>
  </link>

  <!-- ================= massless leaf frame ================= -->
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu_frame"/>
    <origin xyz="0.05 0.03 0.02" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="imu_frame"/>
</robot>

<?xml version="1.0"?>
<!--
  Franka Emika Panda (FER) arm + Franka Hand, written by this project from the numbers in
  shared/robots/panda.toml by assets/robots/generate.py (do not edit by hand: re-run it).
  Kinematics and limits: Franka's published values (reproduce Franka's modified-DH table).
  Inertials: the toml's recommended `inertial` sets: links 1-7 Gaz et al. 2019 (RA-L)
  identified values, link0 Franka CAD, hand and fingers Franka 2025 values.
  Frames: panda_link0 (base, on the mounting face) .. panda_link7, panda_link8 (flange,
  0.107 m past link7, fixed), panda_hand (fixed, -pi/4 about z), panda_hand_tcp (fixed,
  0.1034 m along the hand z), panda_leftfinger / panda_rightfinger (prismatic
  panda_finger_joint1 / 2, 0..0.04 m each, joint2 mimics joint1 with multiplier 1).
  COLLISION MARGIN: every primitive is the toml's covering capsule fit (mesh vertices,
  no margin) with 5 mm added to the radius, i.e. it lies >= 5 mm outside the
  manufacturer's collision mesh everywhere. Capsule fits shorter than 2 mm are written as
  a sphere of radius r + L/2 + margin. panda_link0 uses its bounding box grown by the
  margin on every side except the bottom, which starts 1 mm above the mounting face so
  that the base does not touch the table it stands on. Visuals repeat the collision shapes.
  No meshes. Capsules (<capsule radius length>, axis = local z) need a URDF 1.2 reader
  (urdf-rs reads them; urdfdom logs 'Could not parse collision element' and skips them,
  which leaves the kinematic and inertial model intact).
-->
<robot name="panda">
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="grey"><color rgba="0.3 0.3 0.3 1"/></material>
  <!-- base: collision = bounding box + 5 mm, bottom lifted to z = 0.001 (mounting face at z = 0) -->
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.009" ixy="0" ixz="0.002" iyy="0.0115" iyz="0" izz="0.0085"/>
    </inertial>
    <visual><origin xyz="-0.04125 5e-05 0.073" rpy="0 0 0"/><geometry><box size="0.2357 0.1993 0.144"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.04125 5e-05 0.073" rpy="0 0 0"/><geometry><box size="0.2357 0.1993 0.144"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual><origin xyz="0.0004 -0.0032 -0.11995" rpy="0.1058386 0.0045931 0.0002433"/><geometry><capsule radius="0.081" length="0.0436"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.0019 -0.0503 -0.00275" rpy="-2.1614167 -0.2933224 0.5402475"/><geometry><capsule radius="0.082" length="0.0111"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0004 -0.0032 -0.11995" rpy="0.1058386 0.0045931 0.0002433"/><geometry><capsule radius="0.081" length="0.0436"/></geometry></collision>
    <collision><origin xyz="0.0019 -0.0503 -0.00275" rpy="-2.1614167 -0.2933224 0.5402475"/><geometry><capsule radius="0.082" length="0.0111"/></geometry></collision>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual><origin xyz="-0.00115 -0.11845 0.01055" rpy="-1.3378717 -0.0430458 0.0340307"/><geometry><capsule radius="0.07" length="0.0907"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.0039 -0.0095 0.0401" rpy="-3.0959102 0.0882492 -2.1866404"/><geometry><capsule radius="0.071" length="0.0704"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.00115 -0.11845 0.01055" rpy="-1.3378717 -0.0430458 0.0340307"/><geometry><capsule radius="0.07" length="0.0907"/></geometry></collision>
    <collision><origin xyz="0.0039 -0.0095 0.0401" rpy="-3.0959102 0.0882492 -2.1866404"/><geometry><capsule radius="0.071" length="0.0704"/></geometry></collision>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual><origin xyz="0.0028 0.00145 -0.04785" rpy="0.005291 0.0232759 6.16e-05"/><geometry><capsule radius="0.069" length="0.0946"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.0745 0.0368 -0.00395" rpy="1.5068341 0.0123707 0.0116037"/><geometry><capsule radius="0.07" length="0.0486"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0028 0.00145 -0.04785" rpy="0.005291 0.0232759 6.16e-05"/><geometry><capsule radius="0.069" length="0.0946"/></geometry></collision>
    <collision><origin xyz="0.0745 0.0368 -0.00395" rpy="1.5068341 0.0123707 0.0116037"/><geometry><capsule radius="0.07" length="0.0486"/></geometry></collision>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual><origin xyz="-0.0026 0.0038 0.0468" rpy="2.9168815 0.1492877 1.1706241"/><geometry><capsule radius="0.068" length="0.0364"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.06855 0.05315 0.0051" rpy="1.5399479 0.2536923 0.2460633"/><geometry><capsule radius="0.067" length="0.1072"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.0026 0.0038 0.0468" rpy="2.9168815 0.1492877 1.1706241"/><geometry><capsule radius="0.068" length="0.0364"/></geometry></collision>
    <collision><origin xyz="-0.06855 0.05315 0.0051" rpy="1.5399479 0.2536923 0.2460633"/><geometry><capsule radius="0.067" length="0.1072"/></geometry></collision>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual><origin xyz="-0.00045 0.0007 -0.22145" rpy="0 0.0299312 0"/><geometry><capsule radius="0.069" length="0.0168"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.00035 0.08635 -0.0904" rpy="-0.0719201 -0.0018425 6.63e-05"/><geometry><capsule radius="0.067" length="0.1629"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.00025 0.02235 -0.00045" rpy="-1.565788 -0.0116855 0.0116271"/><geometry><capsule radius="0.063" length="0.06"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.00045 0.0007 -0.22145" rpy="0 0.0299312 0"/><geometry><capsule radius="0.069" length="0.0168"/></geometry></collision>
    <collision><origin xyz="-0.00035 0.08635 -0.0904" rpy="-0.0719201 -0.0018425 6.63e-05"/><geometry><capsule radius="0.067" length="0.1629"/></geometry></collision>
    <collision><origin xyz="-0.00025 0.02235 -0.00045" rpy="-1.565788 -0.0116855 0.0116271"/><geometry><capsule radius="0.063" length="0.06"/></geometry></collision>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual><origin xyz="0.00345 0.0006 0.0141" rpy="0.3347368 0.1427502 0.0241573"/><geometry><capsule radius="0.065" length="0.005"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.0791 0.00865 0.0013" rpy="-1.6135967 -0.2712624 0.2829737"/><geometry><capsule radius="0.065" length="0.0486"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.00345 0.0006 0.0141" rpy="0.3347368 0.1427502 0.0241573"/><geometry><capsule radius="0.065" length="0.005"/></geometry></collision>
    <collision><origin xyz="0.0791 0.00865 0.0013" rpy="-1.6135967 -0.2712624 0.2829737"/><geometry><capsule radius="0.065" length="0.0486"/></geometry></collision>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual><origin xyz="0.00035 0.00045 0.0809" rpy="0 0 0"/><geometry><sphere radius="0.061"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="0.0446 0.0448 0.0798" rpy="0 0 0"/><geometry><sphere radius="0.056"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.00035 0.00045 0.0809" rpy="0 0 0"/><geometry><sphere radius="0.061"/></geometry></collision>
    <collision><origin xyz="0.0446 0.0448 0.0798" rpy="0 0 0"/><geometry><sphere radius="0.056"/></geometry></collision>
  </link>
  <!-- flange frame (Franka DH 'Flange', d = 0.107 m); massless, no geometry -->
  <link name="panda_link8"/>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-3.76e-05 0.0119128 0.020726" rpy="0 0 0"/>
      <mass value="0.6544"/>
      <inertia ixx="0.00186" ixy="0" ixz="0" iyy="0.0003" iyz="-2e-05" izz="0.00174"/>
    </inertial>
    <visual><origin xyz="0.0005 0.0077 0.00865" rpy="-1.5356321 0.0023054 -0.0022257"/><geometry><capsule radius="0.038" length="0.1736"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.0006 -0.00015 0.048" rpy="-1.5322448 -0.0011336 0.0010907"/><geometry><capsule radius="0.032" length="0.1765"/></geometry><material name="white"/></visual>
    <collision><origin xyz="0.0005 0.0077 0.00865" rpy="-1.5356321 0.0023054 -0.0022257"/><geometry><capsule radius="0.038" length="0.1736"/></geometry></collision>
    <collision><origin xyz="0.0006 -0.00015 0.048" rpy="-1.5322448 -0.0011336 0.0010907"/><geometry><capsule radius="0.032" length="0.1765"/></geometry></collision>
  </link>
  <!-- tool centre point between the finger tips, 0.1034 m along the hand z; frame only -->
  <link name="panda_hand_tcp"/>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.015285 0.0219675" rpy="0 0 0"/>
      <mass value="0.0291"/>
      <inertia ixx="8.49e-06" ixy="0" ixz="0" iyy="8.53e-06" iyz="-1.06e-06" izz="1.77e-06"/>
    </inertial>
    <visual><origin xyz="0.0002 0.0113 0.02305" rpy="0.1768086 0.0113472 0.0010058"/><geometry><capsule radius="0.022" length="0.0353"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.0002 0.0113 0.02305" rpy="0.1768086 0.0113472 0.0010058"/><geometry><capsule radius="0.022" length="0.0353"/></geometry></collision>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0.015285 0.0219675" rpy="0 0 0"/>
      <mass value="0.0291"/>
      <inertia ixx="8.49e-06" ixy="0" ixz="0" iyy="8.53e-06" iyz="-1.06e-06" izz="1.77e-06"/>
    </inertial>
    <visual><origin xyz="0.0002 0.0113 0.02305" rpy="0.1768086 0.0113472 0.0010058"/><geometry><capsule radius="0.022" length="0.0353"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.0002 0.0113 0.02305" rpy="0.1768086 0.0113472 0.0010058"/><geometry><capsule radius="0.022" length="0.0353"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87.0"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87.0"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12.0"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.785398163397448"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100.0"/>
    <dynamics damping="0.3" friction="0"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100.0"/>
    <dynamics damping="0.3" friction="0"/>
    <mimic joint="panda_finger_joint1" multiplier="1.0" offset="0"/>
  </joint>
</robot>

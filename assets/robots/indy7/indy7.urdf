<?xml version="1.0"?>
<!--
  Neuromeka Indy7 (6 dof) with an F/T sensor and a wiper, written by this project from the
  numbers in shared/robots/indy7.toml by assets/robots/generate.py (do not edit by hand).
  Kinematics/limits: Neuromeka indy-ros2 kinematics.yaml / joint_limits.yaml. Inertials: the
  toml's recommended COM-centred `inertial` sets (derived from Neuromeka's published tensors).
  Frames: link0 (base, on the mounting face) .. link6, tcp (tool flange, 0.06 m along link6 z;
  the toml's joint 'tcp' is named tcp_joint here so that joint and link names differ),
  ft_sensor_link (sensor body), ft_sensor (measuring face), wiper_holder, wiper_sponge,
  wiper_pad (centre of the sponge's contact face). All tool frames are parallel to tcp:
  +z points out of the flange, away from the arm (into the surface when wiping).

  TOOL DESIGN (not in any source; chosen here, all along the tcp z axis):
    F/T sensor body: cylinder 75 mm dia x 35 mm, 0.25 kg (size class of
      an ATI Mini58 / Robotous RFT80 with adapter), solid-cylinder inertia, mounted on tcp;
      measuring face (frame ft_sensor) at z = 0.035 m past tcp.
    wiper holder: adapter disc 75 mm dia x 10 mm (0.06 kg) + backing
      plate 140 x 50 x 12 mm (0.14 kg, aluminium/PLA), total 22 mm thick.
    sponge pad: 140 mm wide (along wiper_pad x) x 50 mm deep (along y) x
      30 mm thick, 0.06 kg (damp). Wipe along the pad's y axis: the 140 mm
      width (x) spans a 10 cm strip with 2 cm to spare on each side.
    wiper_pad frame: 0.087 m past tcp (0.035 + 0.022 + 0.03), centre of the contact face.
    mass of the wiper (holder + sponge) 0.26 kg; whole tool incl. sensor 0.51 kg.

  COLLISION MARGIN: arm links use the toml's covering capsule fits (mesh vertices, no
  margin) with 5 mm added to each radius; link0 uses its bounding box + 5 mm except
  at the bottom, which starts 1 mm above the mounting face. Sensor body and holder:
  true size + 5 mm on every side. Sponge: + 2 mm on its four sides and its back, NO margin
  on the contact face, so a pad resting on the surface touches it without penetrating.
  Visuals repeat the collision shapes. No meshes. Capsules need a URDF 1.2 reader
  (urdf-rs reads them; urdfdom logs and skips them).
-->
<robot name="indy7">
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>
  <material name="yellow"><color rgba="0.95 0.85 0.2 1"/></material>
  <!-- base: collision = bounding box + 5 mm, bottom lifted to z = 0.001 -->
  <link name="link0">
    <inertial>
      <origin xyz="0.00131966 -2.18e-06 0.03212832" rpy="0 0 0"/>
      <mass value="1.67030785"/>
      <inertia ixx="0.004888949881" ixy="-1.834805e-06" ixz="4.3868479e-05" iyy="0.004720601043" iyz="1.53012e-07" izz="0.007917991147"/>
    </inertial>
    <visual><origin xyz="-0.01565 0 0.04325" rpy="0 0 0"/><geometry><box size="0.2463 0.215 0.0845"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="-0.01565 0 0.04325" rpy="0 0 0"/><geometry><box size="0.2463 0.215 0.0845"/></geometry></collision>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="-0.00023749 -0.04310313 0.13245396" rpy="0 0 0"/>
      <mass value="11.44444535"/>
      <inertia ixx="0.128605707147" ixy="-2.158222e-06" ixz="1.5527908e-05" iyy="0.104015415682" iyz="0.044506068557" izz="0.038768420497"/>
    </inertial>
    <visual><origin xyz="-0.00225 0.00015 0.07705" rpy="-0.0039215 -0.0587554 0.0001152"/><geometry><capsule radius="0.089" length="0.0767"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.00075 -0.0391 0.2" rpy="-2.1704414 0.0198196 -0.037554"/><geometry><capsule radius="0.089" length="0.0858"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.00225 0.00015 0.07705" rpy="-0.0039215 -0.0587554 0.0001152"/><geometry><capsule radius="0.089" length="0.0767"/></geometry></collision>
    <collision><origin xyz="0.00075 -0.0391 0.2" rpy="-2.1704414 0.0198196 -0.037554"/><geometry><capsule radius="0.089" length="0.0858"/></geometry></collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="-0.29477536 -2.361e-05 0.04762554" rpy="0 0 0"/>
      <mass value="5.84766553"/>
      <inertia ixx="0.022733798214" ixy="8.7627683e-05" ixz="-0.029690955597" iyy="0.201551079189" iyz="-8.335343e-06" izz="0.192122834456"/>
    </inertial>
    <visual><origin xyz="-0.1715 0.00055 0.08125" rpy="2.9441971 1.5547518 2.9410255"/><geometry><capsule radius="0.082" length="0.2861"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.0001 -0.0004 0.04235" rpy="0.0061068 -0.0122129 -3.73e-05"/><geometry><capsule radius="0.083" length="0.0656"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.43775 -0.00025 0.0437" rpy="-0.0137491 0.4725687 -0.0033106"/><geometry><capsule radius="0.072" length="0.0899"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.1715 0.00055 0.08125" rpy="2.9441971 1.5547518 2.9410255"/><geometry><capsule radius="0.082" length="0.2861"/></geometry></collision>
    <collision><origin xyz="-0.0001 -0.0004 0.04235" rpy="0.0061068 -0.0122129 -3.73e-05"/><geometry><capsule radius="0.083" length="0.0656"/></geometry></collision>
    <collision><origin xyz="-0.43775 -0.00025 0.0437" rpy="-0.0137491 0.4725687 -0.0033106"/><geometry><capsule radius="0.072" length="0.0899"/></geometry></collision>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="-0.16804016 0.00021421 -0.07000383" rpy="0 0 0"/>
      <mass value="2.68206064"/>
      <inertia ixx="0.003028441635" ixy="2.162686e-05" ixz="-0.001868520907" iyy="0.024762339792" iyz="3.491105e-06" izz="0.02449042202"/>
    </inertial>
    <visual><origin xyz="-0.12475 0.00065 -0.07415" rpy="0.390607 1.5626364 0.3875118"/><geometry><capsule radius="0.059" length="0.2254"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.0002 0 -0.05695" rpy="0 -0.0025284 0"/><geometry><capsule radius="0.058" length="0.0792"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.12475 0.00065 -0.07415" rpy="0.390607 1.5626364 0.3875118"/><geometry><capsule radius="0.059" length="0.2254"/></geometry></collision>
    <collision><origin xyz="-0.0002 0 -0.05695" rpy="0 -0.0025284 0"/><geometry><capsule radius="0.058" length="0.0792"/></geometry></collision>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="-0.00026847 -0.0709844 0.07649128" rpy="0 0 0"/>
      <mass value="2.12987371"/>
      <inertia ixx="0.004795222217" ixy="1.659391e-06" ixz="3.941736e-06" iyy="0.001968894498" iyz="0.001098411093" izz="0.004229980693"/>
    </inertial>
    <visual><origin xyz="-0.00035 -0.04745 0.08025" rpy="-1.6534803 -0.0099105 0.0107657"/><geometry><capsule radius="0.055" length="0.0909"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.00045 5e-05 0.02805" rpy="-0.0093455 0.083911 -0.0003923"/><geometry><capsule radius="0.056" length="0.0108"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.00035 -0.04745 0.08025" rpy="-1.6534803 -0.0099105 0.0107657"/><geometry><capsule radius="0.055" length="0.0909"/></geometry></collision>
    <collision><origin xyz="0.00045 5e-05 0.02805" rpy="-0.0093455 0.083911 -0.0003923"/><geometry><capsule radius="0.056" length="0.0108"/></geometry></collision>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="-0.09796232 -0.00023114 0.06445892" rpy="0 0 0"/>
      <mass value="2.22412271"/>
      <inertia ixx="0.001811727255" ixy="-4.809166e-06" ixz="0.000775446288" iyy="0.006397734185" iyz="4.262718e-06" izz="0.006203779279"/>
    </inertial>
    <visual><origin xyz="-0.07335 -0.0001 0.069" rpy="-1.7681919 1.5638731 -1.7613985"/><geometry><capsule radius="0.055" length="0.1474"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.00065 0.0006 0.02835" rpy="-0.0570808 0.1970823 -0.0056446"/><geometry><capsule radius="0.056" length="0.0108"/></geometry><material name="white"/></visual>
    <collision><origin xyz="-0.07335 -0.0001 0.069" rpy="-1.7681919 1.5638731 -1.7613985"/><geometry><capsule radius="0.055" length="0.1474"/></geometry></collision>
    <collision><origin xyz="-0.00065 0.0006 0.02835" rpy="-0.0570808 0.1970823 -0.0056446"/><geometry><capsule radius="0.056" length="0.0108"/></geometry></collision>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="8.147e-05 -0.00046556 0.03079097" rpy="0 0 0"/>
      <mass value="0.38254932"/>
      <inertia ixx="0.000427048258" ixy="3.2549e-07" ixz="1.2964e-07" iyy="0.000434948635" iyz="-4.03861e-07" izz="0.000583104545"/>
    </inertial>
    <visual><origin xyz="0 0 0.0305" rpy="0 0 0"/><geometry><capsule radius="0.055" length="0.0162"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.0305" rpy="0 0 0"/><geometry><capsule radius="0.055" length="0.0162"/></geometry></collision>
  </link>
  <!-- tool flange (Neuromeka 'tcp', 0.06 m along link6 z); frame only -->
  <link name="tcp"/>
  <!-- F/T sensor body: cylinder 75 mm x 35 mm, 0.25 kg; collision cylinder + 5 mm -->
  <link name="ft_sensor_link">
    <inertial>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000113411" ixy="0" ixz="0" iyy="0.000113411" iyz="0" izz="0.000175781"/>
    </inertial>
    <visual><origin xyz="0 0 0.0175" rpy="0 0 0"/><geometry><cylinder radius="0.0425" length="0.045"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.0175" rpy="0 0 0"/><geometry><cylinder radius="0.0425" length="0.045"/></geometry></collision>
  </link>
  <!-- F/T sensor measuring frame, on the sensor's tool-side face; frame only -->
  <link name="ft_sensor"/>
  <!-- wiper holder: adapter disc + backing plate, 0.20 kg; collision box 140 x 75 x 22 mm + 5 mm -->
  <link name="wiper_holder">
    <inertial>
      <origin xyz="0 0 0.0127" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5.75224e-05" ixy="0" ixz="0" iyy="0.000257022" iyz="0" izz="0.000300021"/>
    </inertial>
    <visual><origin xyz="0 0 0.011" rpy="0 0 0"/><geometry><box size="0.15 0.085 0.032"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.011" rpy="0 0 0"/><geometry><box size="0.15 0.085 0.032"/></geometry></collision>
  </link>
  <!-- sponge 140 x 50 x 30 mm, 0.06 kg; collision + 2 mm on sides/back, 0 on the contact face -->
  <link name="wiper_sponge">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.7e-05" ixy="0" ixz="0" iyy="0.0001025" iyz="0" izz="0.0001105"/>
    </inertial>
    <visual><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><box size="0.144 0.054 0.032"/></geometry><material name="yellow"/></visual>
    <collision><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><box size="0.144 0.054 0.032"/></geometry></collision>
  </link>
  <!-- centre of the pad's contact face; +z points out of the face (into the surface when wiping); frame only -->
  <link name="wiper_pad"/>
  <joint name="joint0" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0 0 0.0775" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.054326191" upper="3.054326191" velocity="2.617993878" effort="431.97"/>
  </joint>
  <joint name="joint1" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 -0.109 0.222" rpy="1.570796326794897 1.570796326794897 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.054326191" upper="3.054326191" velocity="2.617993878" effort="431.97"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="-0.45 0 -0.0305" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.054326191" upper="3.054326191" velocity="2.617993878" effort="197.23"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="-0.267 0 -0.075" rpy="-1.570796326794897 0 1.570796326794897"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.054326191" upper="3.054326191" velocity="3.1415926536" effort="79.79"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 -0.114 0.083" rpy="1.570796326794897 1.570796326794897 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.054326191" upper="3.054326191" velocity="3.1415926536" effort="79.79"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="-0.168 0 0.069" rpy="-1.570796326794897 0 1.570796326794897"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.7524578918" upper="3.7524578918" velocity="3.1415926536" effort="79.79"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="link6"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
  </joint>
  <joint name="ft_sensor_mount" type="fixed">
    <parent link="tcp"/>
    <child link="ft_sensor_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="ft_sensor_joint" type="fixed">
    <parent link="ft_sensor_link"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <joint name="wiper_mount" type="fixed">
    <parent link="ft_sensor"/>
    <child link="wiper_holder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="wiper_sponge_joint" type="fixed">
    <parent link="wiper_holder"/>
    <child link="wiper_sponge"/>
    <origin xyz="0 0 0.022" rpy="0 0 0"/>
  </joint>
  <joint name="wiper_pad_joint" type="fixed">
    <parent link="wiper_sponge"/>
    <child link="wiper_pad"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
</robot>

<?xml version="1.0"?>
<!--
  jumpbot: planar human-inspired jumping robot (foot, shank, thigh, trunk).
  Mass properties: Tab. 1 of Omrcen et al., "Human-inspired jumping robot - development and control of
  dynamic model". SI units throughout (kg, m, kg m^2, N m, rad).

  Conventions (see docs/conventions.md):
  - World: x forward, z up, gravity along -z; the robot moves in the x-z (sagittal) plane, y points to the
    robot's left. Seen from the robot's right side (x to the right, z up), every angle is positive
    counter-clockwise: every rotational joint turns about -y.
  - Link frames: origin at the link's proximal joint (the foot: its tip), x along the link towards the next
    joint, z = x turned 90 deg counter-clockwise in the side view, y = world y. Tab. 1's COG pair is
    (x, z) in this frame; Tab. 1's inertia is iyy about the COG.
  - Zero pose (all q = 0): every link points straight up from the foot tip.
  - ixx (about the link's long axis) and izz are out-of-plane entries that do not affect motion in the x-z
    plane; they are chosen as for a slender link (izz = iyy, ixx = iyy / 5), which is positive definite and
    meets the triangle inequality.

  Kinematic tree, air model (6 DOF, q1..q6):
    world -tip_x (prismatic x, q1)-> tip_x_link -tip_z (prismatic z, q2)-> tip_xz_link
          -toe (revolute, q3, unactuated foot-tip hinge)-> foot -ankle (q4)-> shank -knee (q5)-> thigh
          -hip (q6)-> trunk
  The ground model (4 DOF, q3..q6) is the same tree with tip_x and tip_z locked at the pivot point.
-->
<robot name="jumpbot">
  <link name="world"/>
  <link name="tip_x_link"/>
  <link name="tip_xz_link"/>
  <joint name="tip_x" type="prismatic">
    <parent link="world"/>
    <child link="tip_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="0" velocity="100"/>
  </joint>
  <joint name="tip_z" type="prismatic">
    <parent link="tip_x_link"/>
    <child link="tip_xz_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="0" velocity="100"/>
  </joint>
  <joint name="toe" type="revolute">
    <parent link="tip_xz_link"/>
    <child link="foot"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="0" velocity="100"/>
  </joint>
  <link name="foot">
    <inertial>
      <origin xyz="0.0707 0 -0.0034" rpy="0 0 0"/>
      <mass value="0.399"/>
      <inertia ixx="0.0002114" ixy="0" ixz="0" iyy="0.001057" iyz="0" izz="0.001057"/>
    </inertial>
    <visual>
      <origin xyz="0.04675 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0935 0.04 0.03"/></geometry>
      <material name="foot_colour"><color rgba="0.25 0.25 0.28 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
      <material name="joint_colour"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.044670 0 0.037483" rpy="0 -0.698132 0"/>
      <geometry><box size="0.116625 0.04 0.012"/></geometry>
      <material name="foot_colour"><color rgba="0.25 0.25 0.28 1"/></material>
    </visual>
  </link>
  <link name="shank">
    <inertial>
      <origin xyz="0.1278 0 0.0105" rpy="0 0 0"/>
      <mass value="0.963"/>
      <inertia ixx="0.0014974" ixy="0" ixz="0" iyy="0.007487" iyz="0" izz="0.007487"/>
    </inertial>
    <visual>
      <origin xyz="0.1275 0 0" rpy="0 0 0"/>
      <geometry><box size="0.255 0.04 0.03"/></geometry>
      <material name="shank_colour"><color rgba="0.16 0.42 0.80 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
      <material name="joint_colour"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="ankle" type="revolute">
    <parent link="foot"/>
    <child link="shank"/>
    <origin xyz="0.0935 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.75" upper="0.35" effort="20" velocity="99"/>
  </joint>
  <link name="thigh">
    <inertial>
      <origin xyz="0.1192 0 -0.012" rpy="0 0 0"/>
      <mass value="1.033"/>
      <inertia ixx="0.001488" ixy="0" ixz="0" iyy="0.00744" iyz="0" izz="0.00744"/>
    </inertial>
    <visual>
      <origin xyz="0.127 0 0" rpy="0 0 0"/>
      <geometry><box size="0.254 0.04 0.03"/></geometry>
      <material name="thigh_colour"><color rgba="0.93 0.55 0.12 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
      <material name="joint_colour"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="knee" type="revolute">
    <parent link="shank"/>
    <child link="thigh"/>
    <origin xyz="0.255 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.1" upper="2.6" effort="20" velocity="99"/>
  </joint>
  <link name="trunk">
    <inertial>
      <origin xyz="0.1864 0 -0.012" rpy="0 0 0"/>
      <mass value="2.031"/>
      <inertia ixx="0.0040732" ixy="0" ixz="0" iyy="0.020366" iyz="0" izz="0.020366"/>
    </inertial>
    <visual>
      <origin xyz="0.185 0 0" rpy="0 0 0"/>
      <geometry><box size="0.37 0.04 0.05"/></geometry>
      <material name="trunk_colour"><color rgba="0.78 0.16 0.18 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
      <material name="joint_colour"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="hip" type="revolute">
    <parent link="thigh"/>
    <child link="trunk"/>
    <origin xyz="0.254 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.4" upper="0.5" effort="20" velocity="99"/>
  </joint>
  <link name="foot_tip"/>
  <joint name="foot_tip_fixed" type="fixed">
    <parent link="foot"/>
    <child link="foot_tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="heel"/>
  <joint name="heel_fixed" type="fixed">
    <parent link="foot"/>
    <child link="heel"/>
    <origin xyz="0.08934 0 0.074965" rpy="0 0 0"/>
  </joint>
  <link name="ankle_point"/>
  <joint name="ankle_point_fixed" type="fixed">
    <parent link="shank"/>
    <child link="ankle_point"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="knee_point"/>
  <joint name="knee_point_fixed" type="fixed">
    <parent link="thigh"/>
    <child link="knee_point"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hip_point"/>
  <joint name="hip_point_fixed" type="fixed">
    <parent link="trunk"/>
    <child link="hip_point"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="trunk_top"/>
  <joint name="trunk_top_fixed" type="fixed">
    <parent link="trunk"/>
    <child link="trunk_top"/>
    <origin xyz="0.37 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Gears (paper, Section 2.1): ratio 8 between each Maxon RE 40 and its joint; the motor, gear efficiency
       and amplifier figures are in src/jumpbot_pin/motors/re40.toml. -->
  <transmission name="ankle_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="ankle"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="ankle_motor"><mechanicalReduction>8</mechanicalReduction></actuator>
  </transmission>
  <transmission name="knee_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="knee"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="knee_motor"><mechanicalReduction>8</mechanicalReduction></actuator>
  </transmission>
  <transmission name="hip_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hip"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="hip_motor"><mechanicalReduction>8</mechanicalReduction></actuator>
  </transmission>
</robot>

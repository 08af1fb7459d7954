<?xml version="1.0"?>
<!--
  arm4: the built-in anthropomorphic 4-DoF right arm of sdmp (three shoulder joints, one elbow),
  holding a table-tennis racket. Base frame = the shoulder joint centre: x forward, y left, z up.
  At q = 0 the arm hangs straight down (-z), the elbow axis points along -y.
  Lengths: upper arm 0.30 m, forearm 0.26 m (elbow to wrist), wrist to racket centre 0.16 m.
-->
<robot name="arm4">
  <link name="shoulder"/>
  <link name="shoulder_flexion_link"/>
  <link name="shoulder_abduction_link"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="hand"/>
  <link name="racket"/>

  <!-- Forward flexion (+) / extension (-): raises the arm forward, about -y. -->
  <joint name="shoulder_flexion" type="revolute">
    <parent link="shoulder"/>
    <child link="shoulder_flexion_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="3.0" effort="60" velocity="10"/>
  </joint>

  <!-- Abduction (+, away from the body to the right) / adduction (-), about -x. -->
  <joint name="shoulder_abduction" type="revolute">
    <parent link="shoulder_flexion_link"/>
    <child link="shoulder_abduction_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="2.6" effort="60" velocity="10"/>
  </joint>

  <!-- Humeral rotation about the upper arm's long axis (z; the arm hangs along -z). -->
  <joint name="shoulder_rotation" type="revolute">
    <parent link="shoulder_abduction_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="40" velocity="10"/>
  </joint>

  <!-- Elbow flexion (+) at the end of the 0.30 m upper arm, about -y. -->
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="2.6" effort="40" velocity="12"/>
  </joint>

  <!-- The wrist is rigid (fixed joints, folded into the chain by the loader). -->
  <joint name="wrist" type="fixed">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
  </joint>

  <joint name="racket_mount" type="fixed">
    <parent link="hand"/>
    <child link="racket"/>
    <origin xyz="0 0 -0.16" rpy="0 0 0"/>
  </joint>
</robot>

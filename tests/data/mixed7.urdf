<?xml version="1.0"?>
<!-- Synthetic 7-DoF arm with mixed joint axes, a continuous joint and a side branch, for FK tests. -->
<robot name="mixed7">
  <link name="base"/>
  <link name="mount"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="l7"/>
  <link name="flange"/>
  <link name="tool"/>
  <link name="camera"/>
  <joint name="mount_joint" type="fixed">
    <parent link="base"/>
    <child link="mount"/>
    <origin xyz="0.05 -0.02 0.1" rpy="0.1 0 0.3"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="mount"/>
    <child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="87" velocity="2.175"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0.05 0.1" rpy="0 0.2 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="87" velocity="2.175"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.02 0 0.25" rpy="0.3 -0.2 0.5"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="0.5" effort="87" velocity="2.175"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3" upper="3" effort="87" velocity="2.175"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="0 0.03 0.1" rpy="-0.4 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="87" velocity="2.175"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="l6"/>
    <child link="l7"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="1 2 -2"/>
    <limit lower="-3" upper="3" effort="87" velocity="2.175"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="l7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.05" rpy="0 0 1.0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0.01 0.02 0.12" rpy="0.2 0.1 0"/>
  </joint>
  <joint name="camera_joint" type="fixed">
    <parent link="l4"/>
    <child link="camera"/>
    <origin xyz="0.05 0 0.05" rpy="0 1.2 0"/>
  </joint>
</robot>

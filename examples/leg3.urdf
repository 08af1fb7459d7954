<?xml version="1.0"?>
<!--
  leg3: a planar three-joint human leg (hip, knee, ankle, all about the horizontal y axis)
  for the rhythmic SDMPs (issue 24) and the step_over task.
  Frames: the base link `ground` lies on the ground right under the hip: x forward, y left,
  z up, so every height in the base frame is a height above the ground. The hip is fixed
  0.93 m above it (a treadmill frame: the hip does not move, the foot moves backward in
  stance and forward in swing).
  At q = 0 the leg stands straight: thigh and shank hang along -z, the foot's sole is flat
  on the ground (z = 0) with the toe 0.17 m in front of the ankle.
  Signs: hip flexion (+) swings the thigh forward (axis -y); knee flexion (+) swings the
  shank backward relative to the thigh (axis +y); ankle dorsiflexion (+) lifts the toe
  (axis -y), plantarflexion is negative.
  Lengths: thigh 0.44 m (hip to knee), shank 0.42 m (knee to ankle), the ankle 0.07 m above
  the sole; the foot from the heel (0.05 m behind the ankle) to the toe (0.17 m in front),
  0.22 m. The tip link `toe` is the front end of the sole: (0.17, 0, -0.07) in the foot
  frame; the heel is (-0.22, 0, 0) in the toe frame.
  Planar forward kinematics (x forward, z up; a1 = hip, a2 = hip - knee, a3 = a2 + ankle):
    knee  = (0, 0.93) + 0.44 (sin a1, -cos a1)
    ankle = knee + 0.42 (sin a2, -cos a2)
    toe   = ankle + (0.17 cos a3 + 0.07 sin a3, 0.17 sin a3 - 0.07 cos a3)
  Inertials: a 73 kg adult male after de Leva (1996), J. Biomech. 29(9): segment masses
  14.16 % (thigh), 4.33 % (shank), 1.37 % (foot) of body mass; centres of mass 40.95 % of
  the thigh from the hip, 44.59 % of the shank from the knee, 44.15 % of the foot from the
  heel; principal moments from de Leva's radii of gyration (sagittal about x, transverse
  about y, longitudinal along the segment) on this file's lengths, products neglected.
  Efforts (N m): above the peak sagittal moments of walking (hip and knee ~1 N m/kg, ankle
  ~1.5 N m/kg); velocities (rad/s): of the order of what sprinting reaches (hip ~12, knee
  ~16, ankle ~12); normal walking stays near half of them (knee ~5-7 in swing), the
  fastest high steps of examples/demos/gait reach hip 7.6, knee 11.4, ankle 6.1.
  Collision: capsules (cylinders, read as their capsules) on the thigh, the shank and the
  foot (the sole: heel to toe, its bottom at the sole).
-->
<robot name="leg3">
  <link name="ground"/>
  <link name="thigh">
    <!-- 10.34 kg; radii of gyration 0.329 / 0.329 / 0.149 x 0.44 m -->
    <inertial>
      <origin xyz="0 0 -0.180" rpy="0 0 0"/>
      <mass value="10.34"/>
      <inertia ixx="0.2167" ixy="0" ixz="0" iyy="0.2167" iyz="0" izz="0.0444"/>
    </inertial>
    <!-- Hip to knee: the capsule of r 0.07 spans z 0..-0.44. -->
    <collision>
      <origin xyz="0 0 -0.22" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.30"/></geometry>
    </collision>
  </link>
  <link name="shank">
    <!-- 3.16 kg; radii of gyration 0.255 / 0.249 / 0.103 x 0.42 m -->
    <inertial>
      <origin xyz="0 0 -0.187" rpy="0 0 0"/>
      <mass value="3.16"/>
      <inertia ixx="0.0362" ixy="0" ixz="0" iyy="0.0346" iyz="0" izz="0.0059"/>
    </inertial>
    <!-- Knee to ankle: the capsule of r 0.045 spans z 0..-0.42. -->
    <collision>
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.33"/></geometry>
    </collision>
  </link>
  <link name="foot">
    <!-- 1.00 kg; radii of gyration 0.124 (long, x) / 0.245 (y) / 0.257 (z) x 0.22 m -->
    <inertial>
      <origin xyz="0.047 0 -0.04" rpy="0 0 0"/>
      <mass value="1.00"/>
      <inertia ixx="0.00074" ixy="0" ixz="0" iyy="0.0029" iyz="0" izz="0.0032"/>
    </inertial>
    <!-- The sole, heel to toe: the capsule of r 0.025 spans x -0.05..0.17 at z -0.045
         (its bottom at the sole, z -0.07). -->
    <collision>
      <origin xyz="0.06 0 -0.045" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.17"/></geometry>
    </collision>
  </link>
  <link name="toe"/>

  <!-- Hip flexion (+) / extension (-), 0.93 m above the ground, about -y. -->
  <joint name="hip" type="revolute">
    <parent link="ground"/>
    <child link="thigh"/>
    <origin xyz="0 0 0.93" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.52" upper="2.0" effort="150" velocity="12"/>
  </joint>

  <!-- Knee flexion (+) at the end of the 0.44 m thigh, about +y (slight hyperextension allowed). -->
  <joint name="knee" type="revolute">
    <parent link="thigh"/>
    <child link="shank"/>
    <origin xyz="0 0 -0.44" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.09" upper="2.3" effort="150" velocity="16"/>
  </joint>

  <!-- Ankle dorsiflexion (+) / plantarflexion (-) at the end of the 0.42 m shank, about -y. -->
  <joint name="ankle" type="revolute">
    <parent link="shank"/>
    <child link="foot"/>
    <origin xyz="0 0 -0.42" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.87" upper="0.52" effort="150" velocity="12"/>
  </joint>

  <!-- The toe: the front end of the sole. -->
  <joint name="toe_tip" type="fixed">
    <parent link="foot"/>
    <child link="toe"/>
    <origin xyz="0.17 0 -0.07" rpy="0 0 0"/>
  </joint>
</robot>

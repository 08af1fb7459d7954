# Joint limits of examples/arm4.urdf (the built-in human-sized arm with a racket) that a
# human arm keeps in a brisk reach, MoveIt's joint_limits.yaml format: for the obstacle rule
# (examples/obstacle.json: a reach over a box).
#
# Why not arm4_joint_limits.yaml: those are set 1.5-2x above what the built-in *swing*
# needs so that the swing's limits bite, and no reach demonstration keeps them: the 15
# reach demos (examples/demos/reach, a human's reaches of 0.82-1.20 s) peak at 4.8-6.8 rad/s
# and 32.6-67.5 rad/s^2 at the elbow (second differences of their CSVs), against 5 rad/s and
# 30 rad/s^2 there; the reach's most natural clearing style needs 46.5 rad/s^2. A limit no
# demonstration of the task keeps is not a property of the arm but of the file.
#
# Here: about what a human arm does in fast reaching and pointing (peak elbow velocities of
# 5-15 rad/s and accelerations of 50-200 rad/s^2 are common in fast elbow movements), under
# the URDF's <limit velocity> (10 10 10 12 rad/s) and 1.5x above the demos' own peaks
#   |qd|   3.2  1.0  4.2  6.8 rad/s     |qdd|  18.4  4.6  27.7  67.5 rad/s^2
# (shoulder_flexion, shoulder_abduction, shoulder_rotation, elbow; efforts: the URDF's).
joint_limits:
  shoulder_flexion:
    has_velocity_limits: true
    max_velocity: 8.0
    has_acceleration_limits: true
    max_acceleration: 80.0
    has_jerk_limits: true
    max_jerk: 4000.0
  shoulder_abduction:
    has_velocity_limits: true
    max_velocity: 8.0
    has_acceleration_limits: true
    max_acceleration: 80.0
    has_jerk_limits: true
    max_jerk: 4000.0
  shoulder_rotation:
    has_velocity_limits: true
    max_velocity: 8.0
    has_acceleration_limits: true
    max_acceleration: 80.0
    has_jerk_limits: true
    max_jerk: 4000.0
  elbow:
    has_velocity_limits: true
    max_velocity: 10.0
    has_acceleration_limits: true
    max_acceleration: 100.0
    has_jerk_limits: true
    max_jerk: 4000.0

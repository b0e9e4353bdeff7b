name: crash_joint_tolerance_geos_3r
description: >-
  CRASH, not a wrong answer. A joint goal with goal_joint_tolerance 1e300: its tip relaxation's
  tolerance (4.4e300 m) reaches check_goal_region, whose reach-disk polygon of that radius makes
  GEOS raise "TopologyException: Result area inconsistent with overlay operation" out of plan().
  Point and pose goals with goal_tolerance >= about 1e200 crash the same way (a point-goal bug the
  new kinds inherit). Expected: feasible (every configuration is a goal).
expect: feasible
robot:
  link_lengths: [1.0, 0.8, 0.6]
  link_radius: 0.0
  joint_limits: [null, null, null]
obstacles:
- circle: {center: [1.5, 0.5], radius: 0.3}
start: [0.0, 0.0, 0.0]
goal_joints: [3.0, 0.2, 0.3]
goal_joint_tolerance: 1.0e+300

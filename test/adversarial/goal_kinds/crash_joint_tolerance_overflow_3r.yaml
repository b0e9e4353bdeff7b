name: crash_joint_tolerance_overflow_3r
description: >-
  CRASH, not a wrong answer. A joint goal with goal_joint_tolerance 1e308 (finite and positive,
  so the Query is accepted; every configuration is a goal, the start included): plan() raises
  SceneError "goal_tolerance must be finite, got inf" from Query.tip_relaxation, whose tolerance
  t * sum_j (l_j + .. + l_n) overflows to inf. Expected: feasible (the one-point trajectory).
expect: feasible
robot:
  link_lengths: [1.0, 0.8, 0.6]
  link_radius: 0.0
  joint_limits: [null, null, null]
obstacles:
- circle: {center: [1.5, 0.5], radius: 0.3}
start: [0.0, 0.0, 0.0]
goal_joints: [0.1, 0.2, 0.3]
goal_joint_tolerance: 1.0e+308

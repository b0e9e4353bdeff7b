name: limited_q1_goal_behind_2r
description: 'q1 in [-0.5, 0.5], q2 in [-0.3, 0.3]: the tip stays in front of the
  base'
expect: infeasible
robot:
  link_lengths:
  - 1.0
  - 1.0
  link_radius: 0.0
  joint_limits:
  - - -0.5
    - 0.5
  - - -0.3
    - 0.3
obstacles: []
start:
- 0.0
- 0.0
goal:
- -1.9
- 0.0
goal_tolerance: 0.01

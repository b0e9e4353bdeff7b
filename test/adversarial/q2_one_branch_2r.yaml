name: q2_one_branch_2r
description: q2 limited to the elbow-up branch; the goal is reached elbow up by turning
  joint 1
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 0.7
  link_radius: 0.0
  joint_limits:
  - null
  - - 0.1
    - 2.5
obstacles:
- circle:
    center:
    - -1.2
    - -1.2
    radius: 0.3
start:
- 0.0
- 0.5
goal:
- 0.2
- -1.1
goal_tolerance: 0.01

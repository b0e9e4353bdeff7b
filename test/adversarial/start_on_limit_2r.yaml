name: start_on_limit_2r
description: start exactly on both upper limits; the goal needs q2 from 2 down to
  0 (its lower limit) and q1 to its lower limit
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 0.8
  link_radius: 0.0
  joint_limits:
  - - -1.0
    - 1.0
  - - 0.0
    - 2.0
obstacles:
- circle:
    center:
    - 0.0
    - -1.5
    radius: 0.2
start:
- 1.0
- 2.0
goal:
- 0.9725441505626515
- -1.5146477726542138
goal_tolerance: 0.01

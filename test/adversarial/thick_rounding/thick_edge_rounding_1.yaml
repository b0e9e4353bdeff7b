name: r4_thick_edge_rounding_1
description: 'planner answered feasible: its first point (the start q = [0, 0], link
  2''s tip exactly at (1, 0)) collides: in exact rational arithmetic on these float
  coordinates the tip is 2.76e-13 m closer than the link radius 0.01 to the long edge
  A-B (r^2 - d^2 = 5.524e-15 m^2); the float point-segment distance at ~1e4 m vertex
  coordinates errs by ~1e-12 m, far above rounding_bound (4.4e-15 m)'
robot:
  link_lengths:
  - 0.5
  - 0.5
  link_radius: 0.01
  joint_limits:
  - null
  - null
obstacles:
- polygon:
  - - 3044.3185119601294
    - 6344.67441806691
  - - -3042.3004791309477
    - -6344.683067753129
  - - 2705.933393783477
    - -1297.4572575984912
start:
- 0.0
- 0.0
goal:
- 0.97
- 0.0
goal_tolerance: 0.05

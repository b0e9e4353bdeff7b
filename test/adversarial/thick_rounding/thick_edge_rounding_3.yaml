name: r4_thick_edge_rounding_3
description: 'planner answered feasible: its first point (the start q = [0, 0], link
  2''s tip exactly at (1, 0)) collides: in exact rational arithmetic on these float
  coordinates the tip is 3.62e-14 m closer than the link radius 0.01 to the long edge
  A-B (r^2 - d^2 = 7.247e-16 m^2); the float point-segment distance at ~1e3 m vertex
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
  - - -383.42937627604937
    - 733.5432214467561
  - - 385.44709088396866
    - -733.5339374462034
  - - 89.58189690064435
    - 46.424644764215635
start:
- 0.0
- 0.0
goal:
- 0.97
- 0.0
goal_tolerance: 0.05

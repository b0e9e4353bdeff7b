name: r4_thick_edge_rounding_2
description: 'planner answered infeasible (start_in_collision): the start q = [0,
  0] is free: in exact rational arithmetic on these float coordinates link 2''s tip
  (1, 0) is 2.55e-13 m farther than the link radius 0.01 from the long edge A-B (d^2
  - r^2 = 5.102e-15 m^2), and its tip is within the tolerance of the goal, so the
  one-point trajectory [start] is a solution; the float point-segment distance at
  ~1e4 m coordinates errs by ~1e-12 m'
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
  - - -3043.8376921435647
    - 6783.370217448146
  - - 3045.855938284085
    - -6783.36202731041
  - - 2737.9302010661063
    - 1228.5247553843762
start:
- 0.0
- 0.0
goal:
- 0.97
- 0.0
goal_tolerance: 0.05

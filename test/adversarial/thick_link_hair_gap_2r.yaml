name: thick_link_hair_gap_2r
description: link 1 (radius 0.05) lies in a slot 1e-7 wider than its diameter on each
  side; only link 2 must turn
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 0.5
  link_radius: 0.05
  joint_limits:
  - null
  - null
obstacles:
- polygon:
  - - 0.2
    - 0.050000100000000006
  - - 0.9
    - 0.050000100000000006
  - - 0.9
    - 0.5
  - - 0.2
    - 0.5
- polygon:
  - - 0.2
    - -0.050000100000000006
  - - 0.9
    - -0.050000100000000006
  - - 0.9
    - -0.5
  - - 0.2
    - -0.5
start:
- 0.0
- 0.0
goal:
- 1.2701511529340699
- 0.42073549240394825
goal_tolerance: 0.01

name: wall_slot_0.001_3r
description: links 1-2 (radius 0.05) lie in a slot 0.001 wider than their diameter
  through a wall that cuts the goal's side off from the base; turning joint 3 alone
  reaches the goal (checked independently). Any proof is wrong (goal_region_disconnected
  would be the tempting one); the planner answered unknown here under load.
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 1.0
  - 0.5
  link_radius: 0.05
  joint_limits:
  - null
  - null
  - null
obstacles:
- polygon:
  - - 0.5
    - 0.0505
  - - 0.8
    - 0.0505
  - - 0.8
    - 3.0
  - - 0.5
    - 3.0
- polygon:
  - - 0.5
    - -0.0505
  - - 0.5
    - -3.0
  - - 0.8
    - -3.0
  - - 0.8
    - -0.0505
start:
- 0.0
- 0.0
- 0.0
goal:
- 2.27015115293407
- 0.42073549240394825
goal_tolerance: 0.01

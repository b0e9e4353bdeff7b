name: wall_slot_1em06_3r
description: links 1-2 (radius 0.05) lie in a slot 1e-06 wider than their diameter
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
  - - 0.3181976979805558
    - 0.3889090832059917
  - - 0.5303297323365201
    - 0.601041117561956
  - - -1.5556349186104041
    - 2.6870057685088806
  - - -1.7677669529663687
    - 2.474873734152917
- polygon:
  - - 0.38890908320599177
    - 0.31819769798055575
  - - 2.4748737341529163
    - -1.767766952966369
  - - 2.6870057685088806
    - -1.5556349186104048
  - - 0.6010411175619561
    - 0.53032973233652
start:
- 0.7853981633974483
- 0.0
- 0.0
goal:
- 1.3077343547934475
- 1.902744194322833
goal_tolerance: 0.01

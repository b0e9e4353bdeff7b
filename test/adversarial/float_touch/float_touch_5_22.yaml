name: r5_float_touch_5_22
description: infeasible (start_in_collision), but the start is truly free (true clearance
  5.053e-18 m) and its tip is the goal
robot:
  link_lengths:
  - 0.35352408437302185
  - 0.8382445080407785
  link_radius: 0.0
  joint_limits:
  - null
  - null
obstacles:
- polygon:
  - - 0.31281607747040635
    - 0.16469784427190362
  - - 0.682628173811663
    - 0.4649870301860306
  - - 0.7696769302139229
    - 0.2996524403690759
start:
- 0.4846226189496545
- -0.3810745088867331
goal:
- 1.146570682187167
- 0.25134144977239653
goal_tolerance: 0.0011917685924138005

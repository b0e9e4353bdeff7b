name: limit_far_side_2r
description: 'joint 1 limited to [-3, 3]: the goal 0.48 rad away across the pi seam
  is reached only the long way round (5.8 rad)'
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 1.0
  link_radius: 0.0
  joint_limits:
  - - -3.0
    - 3.0
  - null
obstacles: []
start:
- 2.9
- 0.0
goal:
- -1.941916330299181
- -0.47849865842796485
goal_tolerance: 0.01

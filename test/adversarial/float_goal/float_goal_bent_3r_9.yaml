name: float_goal_bent_3r_9
description: feasible but the final configuration's true tip (exact FK of the float
  angles) misses the goal by 5.45e-16 m beyond the tolerance
robot:
  link_lengths:
  - 3.1631921400407195
  - 3.697849253866073
  - 3.509418149435756
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
obstacles: []
start:
- 2.6099102699604435
- 2.264420081346735
- 2.6278645257488096
goal:
- -0.9210494047300586
- 1.2487176169413239
goal_tolerance: 4.2048844927664802e-19

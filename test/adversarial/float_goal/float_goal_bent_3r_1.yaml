name: float_goal_bent_3r_1
description: feasible but the final configuration's true tip (exact FK of the float
  angles) misses the goal by 1.71e-13 m beyond the tolerance
robot:
  link_lengths:
  - 680.3555359454508
  - 1636.02071383425
  - 879.5353531010451
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
obstacles: []
start:
- 0.23966150518651785
- -1.0698271771715926
- 1.8122509915502087
goal:
- 2253.217302176833
- -314.4834687268093
goal_tolerance: 2.934338232349821e-11

name: float_goal_straight_5r_0
description: 'feasible but the final configuration''s true tip (exact FK of the float
  angles) misses the goal by 1.36e-16 m beyond the tolerance (the goal disk lies wholly
  beyond the arm''s reach: truly infeasible)'
robot:
  link_lengths:
  - 0.7412648310283279
  - 0.7026724082090208
  - 1.9604801395661504
  - 2.117536416980993
  - 1.6342688581896911
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
  - null
  - null
obstacles: []
start:
- 2.2456372993781644
- 0.0
- 0.0
- 0.0
- 0.0
goal:
- -4.471904284736945
- 5.588734225854439
goal_tolerance: 0.0014220828848244777

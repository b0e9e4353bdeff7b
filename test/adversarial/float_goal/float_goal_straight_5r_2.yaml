name: float_goal_straight_5r_2
description: 'feasible but the final configuration''s true tip (exact FK of the float
  angles) misses the goal by 3.27e-16 m beyond the tolerance (the goal disk lies wholly
  beyond the arm''s reach: truly infeasible)'
robot:
  link_lengths:
  - 2.5388892126294023
  - 1.0632948027100317
  - 2.1014564512259297
  - 2.3638852034748368
  - 1.2593811958099475
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
  - null
  - null
obstacles: []
start:
- 0.8368222606646678
- 0.0
- 0.0
- 0.0
- 0.0
goal:
- 7.02792422696696
- 7.790627286856679
goal_tolerance: 1.1652612829504132

name: float_goal_straight_3r_6
description: 'feasible but the final configuration''s true tip (exact FK of the float
  angles) misses the goal by 1.37e-15 m beyond the tolerance (the goal disk lies wholly
  beyond the arm''s reach: truly infeasible)'
robot:
  link_lengths:
  - 4.060124746094844
  - 4.087762012069979
  - 7.20777907426081
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
obstacles: []
start:
- 2.200317124970402
- 0.0
- 0.0
goal:
- -9.042128929232003
- 12.414009264049055
goal_tolerance: 0.0023197640238568173

name: family_10r_infeasible
description: 'Generated (seed 210): 10 links, total length 4.0 m. Two posts at radius 0.258 pin link 1 to a 1.00 rad sector;
  the goal, on the far side, is 0.762 m beyond what links 2..10 reach from any point link 1''s tip can be. Plus 6 random obstacles.
  Infeasible by construction.'
expect: infeasible
robot:
  link_lengths: [0.4299, 0.423876, 0.381426, 0.413297, 0.318342, 0.405308, 0.380885, 0.388749, 0.443775, 0.414442]
obstacles:
- circle:
    center: [-0.041999, -0.254498]
    radius: 0.051588
- circle:
    center: [0.19146, -0.172847]
    radius: 0.051588
- polygon:
  - [-0.657838, 1.115743]
  - [-0.88565, 1.193496]
  - [-0.911517, 1.202421]
  - [-0.928928, 1.259178]
  - [-0.915328, 1.427446]
  - [-0.667859, 1.417528]
- polygon:
  - [-1.10106, -0.742594]
  - [-1.093085, -0.250164]
  - [-0.661688, -0.295371]
  - [-0.946679, -0.723185]
- polygon:
  - [2.943971, -1.187605]
  - [2.748363, -1.179025]
  - [2.734121, -1.103008]
  - [2.802975, -1.036634]
  - [2.887939, -1.044925]
- circle:
    center: [-1.066024, -2.267871]
    radius: 0.2927
- polygon:
  - [-0.252563, 3.293258]
  - [-0.466116, 3.368314]
  - [-0.530106, 3.679709]
  - [-0.127669, 3.453755]
- circle:
    center: [-1.290744, 2.114576]
    radius: 0.1741
start: [-1.241666, 0.674845, 0.593573, 0.329019, -0.724342, 0.376626, -0.183267, 0.771266, -0.65364, 0.72669]
goal: [-1.30403, 3.728539]
goal_tolerance: 0.02

name: family_04r_infeasible
description: 'Generated (seed 204): 4 links, total length 4.0 m. Two posts at radius 0.597 pin link 1 to a 1.00 rad sector;
  the goal, on the far side, is 1.843 m beyond what links 2..4 reach from any point link 1''s tip can be. Plus 6 random obstacles.
  Infeasible by construction.'
expect: infeasible
robot:
  link_lengths: [0.995491, 1.103634, 1.027737, 0.873138]
obstacles:
- circle:
    center: [-0.541667, 0.251709]
    radius: 0.119459
- circle:
    center: [-0.50447, -0.319799]
    radius: 0.119459
- circle:
    center: [-2.121548, -0.723595]
    radius: 0.1451
- circle:
    center: [-0.398973, -1.535951]
    radius: 0.2431
- polygon:
  - [-1.287768, -2.267378]
  - [-1.391252, -2.010086]
  - [-1.068677, -2.170055]
- circle:
    center: [2.476018, 1.246424]
    radius: 0.3314
- polygon:
  - [0.976368, 0.761863]
  - [0.986627, 1.132077]
  - [1.018821, 1.204158]
  - [1.254131, 1.091048]
  - [1.195423, 0.904147]
- circle:
    center: [0.905727, -1.222644]
    radius: 0.3136
start: [-2.984359, -0.705851, -0.364583, 0.753537]
goal: [3.94166, 0.25655]
goal_tolerance: 0.02

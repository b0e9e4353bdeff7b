name: trapped_03r_infeasible
description: 'Generated (seed 503): 3 links, total length 4.0 m. Two posts at radius 0.786 pin link 1 to a 0.70 rad sector;
  the goal, on the far side, is 2.510 m beyond what links 2..3 reach from any point link 1''s tip can be. Plus 0 random obstacles.
  Infeasible by construction. Plus 12 circles hugging the start arm.'
expect: infeasible
robot:
  link_lengths: [1.309839, 1.220768, 1.469393]
obstacles:
- circle:
    center: [0.759692, -0.201276]
    radius: 0.157181
- circle:
    center: [0.71071, 0.335463]
    radius: 0.157181
- circle:
    center: [0.659355, 0.12997]
    radius: 0.054857
- circle:
    center: [0.773038, -0.063502]
    radius: 0.094072
- circle:
    center: [1.063763, 0.170192]
    radius: 0.061917
- circle:
    center: [0.875661, -0.037198]
    radius: 0.062143
- circle:
    center: [2.344503, -0.397267]
    radius: 0.044615
- circle:
    center: [1.973001, -0.387576]
    radius: 0.062741
- circle:
    center: [2.046588, -0.203202]
    radius: 0.07309
- circle:
    center: [1.786284, -0.270878]
    radius: 0.049323
- circle:
    center: [2.822517, -0.385904]
    radius: 0.077603
- circle:
    center: [3.269237, -0.565313]
    radius: 0.058871
- circle:
    center: [3.33634, -0.33782]
    radius: 0.099223
- circle:
    center: [3.43472, -0.560745]
    radius: 0.078583
start: [0.064064, -0.557452, 0.520075]
goal: [-3.933654, -0.358982]
goal_tolerance: 0.02

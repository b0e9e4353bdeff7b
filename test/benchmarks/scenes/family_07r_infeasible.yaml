name: family_07r_infeasible
description: 'Generated (seed 207): 7 links, total length 4.0 m. Two posts at radius 0.298 pin link 1 to a 1.00 rad sector;
  the goal, on the far side, is 0.887 m beyond what links 2..7 reach from any point link 1''s tip can be. Plus 6 random obstacles.
  Infeasible by construction.'
expect: infeasible
robot:
  link_lengths: [0.495837, 0.543448, 0.628195, 0.561008, 0.612363, 0.540113, 0.619036]
obstacles:
- circle:
    center: [-0.080427, -0.286425]
    radius: 0.0595
- circle:
    center: [0.197563, -0.222433]
    radius: 0.0595
- polygon:
  - [0.064119, 0.856598]
  - [0.141632, 0.985543]
  - [0.247568, 1.056607]
  - [0.283924, 0.884049]
- circle:
    center: [-3.020415, 1.968959]
    radius: 0.2771
- circle:
    center: [1.111109, 1.997749]
    radius: 0.1399
- circle:
    center: [-1.54908, 0.57501]
    radius: 0.1989
- circle:
    center: [-0.448979, 3.753536]
    radius: 0.2965
- circle:
    center: [0.431471, -1.0957]
    radius: 0.2559
start: [-1.400895, 0.798054, -0.015887, 0.13789, 0.163109, 0.059744, -0.698899]
goal: [-0.886089, 3.849331]
goal_tolerance: 0.02

name: family_05r_infeasible
description: 'Generated (seed 205): 5 links, total length 4.0 m. Two posts at radius 0.555 pin link 1 to a 1.00 rad sector;
  the goal, on the far side, is 1.708 m beyond what links 2..5 reach from any point link 1''s tip can be. Plus 6 random obstacles.
  Infeasible by construction.'
expect: infeasible
robot:
  link_lengths: [0.925545, 0.709092, 0.898462, 0.697103, 0.769798]
obstacles:
- circle:
    center: [-0.521735, -0.190212]
    radius: 0.111065
- circle:
    center: [-0.121837, -0.541797]
    radius: 0.111065
- polygon:
  - [-1.509612, 1.494255]
  - [-1.639666, 1.731527]
  - [-1.451979, 2.100391]
  - [-1.265428, 2.133738]
- polygon:
  - [-1.994963, -0.721726]
  - [-2.139696, -0.452907]
  - [-2.15457, -0.207901]
  - [-1.829735, -0.162742]
  - [-1.622226, -0.692204]
- polygon:
  - [1.762825, -0.202596]
  - [1.640052, 0.032382]
  - [1.774739, 0.202168]
  - [2.210745, 0.353986]
  - [2.106042, -0.073885]
- polygon:
  - [-1.651849, 0.878679]
  - [-1.503736, 1.073263]
  - [-1.423202, 0.975705]
  - [-1.374489, 0.906633]
- circle:
    center: [3.384275, 0.527141]
    radius: 0.1713
- polygon:
  - [-0.413126, 0.94368]
  - [-0.488808, 0.970604]
  - [-0.487408, 1.164494]
  - [-0.460074, 1.173187]
  - [-0.422707, 1.140884]
  - [-0.256093, 0.982942]
start: [-2.254299, -0.649332, -0.18401, 0.748012, 0.63677]
goal: [2.60812, 2.966515]
goal_tolerance: 0.02

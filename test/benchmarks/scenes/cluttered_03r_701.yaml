name: cluttered_03r_701
description: 'Generated (seed 701): 3 links among 12 random circles and convex polygons; random free start, the goal the tip
  of another random free configuration.'
expect: infeasible
robot:
  link_lengths: [1.348673, 1.363061, 1.288266]
obstacles:
- circle:
    center: [1.130733, -3.472005]
    radius: 0.1366
- polygon:
  - [2.406085, -3.136418]
  - [2.25055, -3.105049]
  - [2.017935, -2.870227]
  - [2.176733, -2.694204]
  - [2.497402, -2.769643]
- circle:
    center: [0.448269, 1.970825]
    radius: 0.2001
- circle:
    center: [0.299044, 2.301088]
    radius: 0.2205
- circle:
    center: [1.349751, -3.508546]
    radius: 0.1466
- circle:
    center: [-3.554123, 0.528628]
    radius: 0.3386
- polygon:
  - [-0.583629, -1.254812]
  - [-0.386603, -1.002946]
  - [-0.285221, -1.018853]
  - [-0.307047, -1.041619]
- polygon:
  - [-0.553572, 2.82431]
  - [-0.793052, 2.834543]
  - [-0.823724, 3.013846]
  - [-0.561268, 3.022776]
- circle:
    center: [0.140138, -1.223409]
    radius: 0.1584
- polygon:
  - [-0.84288, -0.317922]
  - [-0.856449, -0.242238]
  - [-0.870769, -0.155423]
  - [-0.792673, -0.122497]
  - [-0.731994, -0.144762]
  - [-0.767647, -0.302457]
- polygon:
  - [-1.643892, -1.321188]
  - [-1.672867, -1.206905]
  - [-1.673384, -1.085411]
  - [-1.454845, -1.114788]
  - [-1.477717, -1.183595]
  - [-1.522549, -1.306552]
- polygon:
  - [3.445096, -0.466789]
  - [3.404817, 0.001863]
  - [3.927197, 0.043559]
  - [3.90991, -0.338386]
start: [-1.676864, -0.955535, 0.224961]
goal: [2.074677, 2.119526]
goal_tolerance: 0.02
proof: whole-torus conservative grid, 160 cells per joint (test/torus_oracle.py as on branch lift at 17738c4) (torus_oracle)
